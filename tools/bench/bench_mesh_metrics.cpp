// Nearest-neighbour distances for the reconstruction metrics: PCL KD-tree
// against the brute-force baseline (chunked torch::cdist + min), on the
// same random points in the same run; plus marching-cubes throughput on an
// analytic sphere.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "bench_util.h"
#include "core/base/runtime.h"
#include "core/mesh/marching_cubes.h"
#include "core/mesh/mesh_metrics.h"
#include "core/base/clock.h"

namespace {

using higs::Clock;
using higs::bench::seconds_since;

torch::Tensor brute_force_nn(const torch::Tensor& q, const torch::Tensor& t) {
  std::vector<torch::Tensor> parts;
  for (int64_t b = 0; b < q.size(0); b += 2048) {
    const auto chunk = q.slice(0, b, std::min(q.size(0), b + 2048));
    parts.push_back(std::get<0>(torch::cdist(chunk, t).min(1)));
  }
  return torch::cat(parts);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_mesh_metrics");
  int64_t n = 50000;
  double voxel = 0.01;
  higs::bench::BenchOptions bo;
  app.add_option("--points", n, "points per set");
  app.add_option("--voxel", voxel, "marching-cubes voxel size (m) for a unit-radius sphere");
  higs::bench::add_bench_options(app, bo);
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
  torch::NoGradGuard no_grad;

  torch::manual_seed(0);
  const auto a = torch::rand({n, 3});
  const auto b = torch::rand({n, 3});
  auto t0 = Clock::now();
  const auto base = brute_force_nn(a, b);
  const double brute_s = seconds_since(t0);
  t0 = Clock::now();
  const auto fast = higs::nearest_neighbor_distances(a, b);
  const double kd_s = seconds_since(t0);
  const double max_diff = (fast - base).abs().max().item<double>();

  higs::MarchingCubesConfig mc;
  mc.voxel_size_m = voxel;
  const Eigen::Vector3d lo = Eigen::Vector3d::Constant(-1.1), hi = Eigen::Vector3d::Constant(1.1);
  t0 = Clock::now();
  const auto mesh = higs::extract_mesh(
      [](const torch::Tensor& p) { return higs::SdfBatch{p.norm(2, 1) - 1.0f, {}}; }, lo, hi, mc);
  const double mc_s = seconds_since(t0);
  const double lattice_points = std::pow(std::ceil(2.2 / voxel - 1e-9) + 1, 3);

  std::printf("%-36s %12s %12s\n", "case", "seconds", "ratio");
  std::printf("%-36s %12.4f %12s\n", "nn brute force (cdist, baseline)", brute_s, "1.00");
  std::printf("%-36s %12.4f %12.2f\n", "nn PCL KD-tree (build + query)", kd_s, brute_s / kd_s);
  std::printf("max |kd - brute| = %.3g m over %lld x %lld points\n", max_diff,
              static_cast<long long>(n), static_cast<long long>(n));
  std::printf("%-36s %12.4f   %.1f M lattice points/s, %lld faces\n", "marching cubes sphere", mc_s,
              lattice_points / mc_s / 1e6, static_cast<long long>(mesh.num_faces()));
  if (!bo.json_file.empty()) {
    const higs::Json j{{"points", n},
                       {"threads", torch::get_num_threads()},
                       {"nn_brute_force_s", brute_s},
                       {"nn_kdtree_s", kd_s},
                       {"nn_speedup", brute_s / kd_s},
                       {"nn_max_abs_diff_m", max_diff},
                       {"mc_voxel_m", voxel},
                       {"mc_lattice_points", lattice_points},
                       {"mc_seconds", mc_s},
                       {"mc_faces", mesh.num_faces()}};
    higs::bench::write_json(bo.json_file, j);
  }
  return 0;
  });
}
