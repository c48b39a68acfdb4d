#include "bench_util.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <torch/types.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cli/common/app.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/runtime.h"
#include "core/data/synth_folder.h"
#include "core/io/ply_io.h"

namespace higs::bench {
namespace fs = std::filesystem;

double median(std::vector<double> v) {
  if (v.empty()) throw Error("median of no values");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void add_bench_options(CLI::App& app, BenchOptions& options) {
  app.add_option("--threads", options.threads, "torch threads (0 = all cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--json", options.json_file, "write the results as JSON to this file");
}

int run_bench(CLI::App& app, const BenchOptions& options, int argc, char** argv,
              const std::function<int()>& body) {
  use_passive_thread_waits(argv);  // before any OpenMP work (core/base/runtime.h)
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return cli::run_guarded(app.get_name(), [&] {
    configure_allocator();
    configure_threads(options.threads);
    cli::configure_logging(false, false);
    return body();
  });
}

std::string find_shared_data(const std::string& option, const std::string& name) {
  if (option == "none") return "";
  if (option != "auto") return option;
  const char* data = std::getenv("HIGS_DATA_DIR");
  const std::string dir = std::string(data && *data ? data : "../shared/data") + "/" + name;
  if (std::filesystem::exists(dir)) return dir;
  std::printf("(%s not found at '%s': synthetic rooms only)\n", name.c_str(), dir.c_str());
  return "";
}

void write_json(const std::string& path, const Json& j) {
  if (!path.empty()) write_file_atomic(path, j.dump(2) + "\n");
}

namespace {

// Debian's interpreter (where python3-open3d installs) unless HIGS_PYTHON
// names another; a python3 earlier on PATH may lack the module.
std::string python() {
  if (const char* p = std::getenv("HIGS_PYTHON"); p && *p) return p;
  return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

// The script beside the sources: HIGS_OPEN3D_SCRIPT, else the source tree's.
std::string open3d_script() {
  if (const char* s = std::getenv("HIGS_OPEN3D_SCRIPT"); s && *s) return s;
  return std::string(HIGS_SOURCE_DIR) + "/tools/bench/open3d_tsdf.py";
}

}  // namespace

constexpr int kOpen3dAttempts = 3;

Open3dTsdf run_open3d_tsdf(const Dataset& ds, double voxel_size_m, double truncation_m,
                           double max_depth_m, const std::string& work_dir) {
  Open3dTsdf r;
  const std::string script = open3d_script();
  if (!fs::exists(script)) {
    r.skipped = "no script '" + script + "'";
    return r;
  }
  const fs::path dir = fs::path(work_dir) / "frames";
  if (!fs::exists(dir / "poses.txt")) {
    write_synth_folder(ds, dir.string());
  }
  const std::string tag = std::to_string(static_cast<int>(voxel_size_m * 1000 + 0.5)) + "mm";
  const fs::path mesh = fs::path(work_dir) / ("open3d_" + tag + ".ply");
  const fs::path vbg_mesh = fs::path(work_dir) / ("open3d_vbg_" + tag + ".ply");
  const fs::path json = fs::path(work_dir) / ("open3d_" + tag + ".json");
  char args[256];
  std::snprintf(args, sizeof(args), " --voxel %.6f --trunc %.6f --max-depth %.3f", voxel_size_m,
                truncation_m, max_depth_m);
  const std::string cmd = python() + " '" + script + "' --dataset '" + dir.string() + "'" + args + " --mesh '" +
                          mesh.string() + "' --vbg-mesh '" + vbg_mesh.string() + "' --json '" + json.string() + "'";
  // Open3D 0.16.1's VoxelBlockGrid meshing aborts at random on some grids
  // (an internal assertion) after the rest is written (open3d_tsdf.py): run
  // again, up to 3 times in all; then keep the rest without that mesh.
  int status = 0;
  bool partial = false;
  for (r.attempts = 1;; ++r.attempts) {
    fs::remove(json);  // a result must come from this run
    status = std::system(cmd.c_str());
    partial = status != 0 && fs::exists(json) && load_json_file(json.string()).contains("scalable");
    if (!partial || r.attempts == kOpen3dAttempts) break;
  }
  if (status != 0 && !partial) {
    r.skipped = WIFEXITED(status) && WEXITSTATUS(status) == 3 ? "python3 has no open3d module"
                                                              : "open3d_tsdf.py failed (" + cmd + ")";
    return r;
  }
  const Json j = load_json_file(json.string());
  r.available = true;
  const Json& sc = j.at("scalable");
  const Json& vbg = j.at("voxel_block_grid");
  r.scalable_fusion_s = sc.at("fusion_s").get<double>();
  r.scalable_mesh_s = sc.at("mesh_s").get<double>();
  r.vbg_fusion_s = vbg.at("fusion_s").get<double>();
  r.vbg_meshed = vbg.contains("mesh_s");
  if (r.vbg_meshed) r.vbg_mesh_s = vbg.at("mesh_s").get<double>();
  r.blocks = vbg.at("blocks").get<int64_t>();
  r.block_memory_bytes = vbg.at("memory_bytes").get<int64_t>();
  r.mesh = read_ply(mesh.string());
  if (r.vbg_meshed) r.vbg_mesh = read_ply(vbg_mesh.string());
  return r;
}

}  // namespace higs::bench
