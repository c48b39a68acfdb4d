// What every benchmark main shares: timing helpers, the common --threads /
// --json options with the executables' start-up and one-line error handling,
// the JSON writer, and the optional Open3D TSDF cross-check
// (tools/bench/open3d_tsdf.py), so each bench_*.cpp holds only its own
// measurements.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "core/base/clock.h"
#include "core/base/config.h"
#include "core/data/dataset.h"
#include "core/mesh/mesh.h"

namespace higs::bench {

using higs::Clock;
using higs::seconds_since;

// Median of `v` (mean of the middle two for an even count); v non-empty.
double median(std::vector<double> v);

// Process CPU time over all threads: on a loaded machine wall time says
// little, and CPU seconds / threads is the wall time on idle cores.
double cpu_seconds();

struct BenchOptions {
  int threads = 0;        // torch intra-op threads, 0 = all cores
  std::string json_file;  // results as JSON, "" = none
};

// Adds --threads and --json to `app`.
void add_bench_options(CLI::App& app, BenchOptions& options);

// Parses argv, sets the allocator and thread count as the executables do,
// then runs body(); errors become one line and exit code 1.
int run_bench(CLI::App& app, const BenchOptions& options, int argc, char** argv,
              const std::function<int()>& body);

// Writes `j` to `path` atomically; nothing when path is empty.
void write_json(const std::string& path, const Json& j);

// A folder of the shared data sets for a benchmark option: "none" -> "",
// "auto" -> $HIGS_DATA_DIR/<name> (else ../shared/data/<name>) when it
// exists (else "" with a note on stdout), anything else as given.
std::string find_shared_data(const std::string& option, const std::string& name);

// Open3D's TSDF fusion of the same frames (the cross-check row of the TSDF
// baselines). `available` is false, with `skipped` saying why, when python3
// or its open3d module is missing.
struct Open3dTsdf {
  bool available = false;
  std::string skipped;
  double scalable_fusion_s = 0;  // ScalableTSDFVolume integration time
  double scalable_mesh_s = 0;    // its marching cubes
  TriangleMesh mesh;             // ScalableTSDFVolume's mesh (world frame)
  double vbg_fusion_s = 0;       // VoxelBlockGrid integration time (block allocation included)
  bool vbg_meshed = false;       // false when Open3D aborted in extract_triangle_mesh
  double vbg_mesh_s = 0;         // its extract_triangle_mesh
  TriangleMesh vbg_mesh;         // VoxelBlockGrid's mesh (world frame)
  int64_t blocks = 0;            // 8^3 blocks VoxelBlockGrid allocates
  int64_t block_memory_bytes = 0;  // blocks x 8^3 x (tsdf + weight float32)
  int attempts = 0;              // script runs (VoxelBlockGrid meshing aborts are retried)
};

// Writes `ds` as a dataset folder under work_dir (once per work_dir) and runs
// the script there. truncation_m as in TsdfFusionConfig::truncation_m().
Open3dTsdf run_open3d_tsdf(const Dataset& ds, double voxel_size_m, double truncation_m,
                           double max_depth_m, const std::string& work_dir);

}  // namespace higs::bench
