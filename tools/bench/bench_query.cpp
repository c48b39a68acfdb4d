// Fused hierarchical grid query vs the tensor-op reference, forward + backward
// (gradients to the features of every level and to the points; and to the
// features only, as mapping asks), on
//   (a) a dense geometry grid: 2 levels (0.5 m, 0.1 m) x 4 features over 10 x 10 x 4 m;
//   (b) a sparse vision-language grid: 2 levels (0.5 m, 0.1 m) x 64 features
//       allocated within 0.2 m of a synthetic surface (floor, two walls, a sphere).
// Loss = sum(features * W), W random. Times are medians over --repeats after one warm-up.
//
// Peak memory: each (scene, variant) runs once more in a child process (this
// executable re-run with --child). The child builds the scene, warms up on a
// few points (thread pools), resets the kernel's peak-RSS counter
// (/proc/self/clear_refs = 5), records VmRSS, runs one forward+backward and
// reads VmHWM. Peak = VmHWM - VmRSS: every byte the pass made resident, from
// any allocator, without hooking torch's CPU allocator.
#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "bench_util.h"
#include "core/base/runtime.h"
#include "core/base/config.h"
#include "core/grid/grid_query.h"
#include "core/grid/grid_query_reference.h"
#include "core/grid/hierarchical_grid.h"

namespace {

using higs::GridSpec;
using higs::HierarchicalGrid;
using higs::Json;

struct Scene {
  HierarchicalGrid grid{nullptr};
  torch::Tensor points, weights;
  double hit_all8 = 1.0, hit_any = 1.0;  // fraction of points with allocated fine corners
};

// Uniform samples on a floor (z = 0.3), walls x = 0.5 and y = 9.5, and a sphere.
torch::Tensor surface_samples(int64_t n) {
  const int64_t per = n / 4;
  auto u = [](int64_t k, double lo, double hi) { return lo + (hi - lo) * torch::rand({k}, torch::kFloat64); };
  auto cst = [](int64_t k, double v) { return torch::full({k}, v, torch::kFloat64); };
  std::vector<torch::Tensor> parts;
  parts.push_back(torch::stack({u(per, 0.2, 9.8), u(per, 0.2, 9.8), cst(per, 0.3)}, 1));
  parts.push_back(torch::stack({cst(per, 0.5), u(per, 0.2, 9.8), u(per, 0.2, 3.8)}, 1));
  parts.push_back(torch::stack({u(per, 0.2, 9.8), cst(per, 9.5), u(per, 0.2, 3.8)}, 1));
  const int64_t rest = n - 3 * per;
  torch::Tensor dir = torch::randn({rest, 3}, torch::kFloat64);
  dir = dir / dir.norm(2, 1, true);
  parts.push_back(torch::tensor({5.0, 5.0, 2.0}, torch::kFloat64) + 1.2 * dir);
  return torch::cat(parts, 0).to(torch::kFloat32);
}

Scene make_scene(bool sparse, int64_t n_points) {
  torch::manual_seed(sparse ? 2 : 1);
  const Eigen::Vector3d lo(0, 0, 0), hi(10, 10, 4);
  Scene s;
  if (!sparse) {
    s.grid = HierarchicalGrid(GridSpec::default_sdf(lo, hi));
    s.points = torch::rand({n_points, 3}) * torch::tensor({10.0f, 10.0f, 4.0f});
  } else {
    s.grid = HierarchicalGrid(GridSpec::default_vl(lo, hi));
    s.grid->allocate_near(surface_samples(400000), 0.2);
    s.points = surface_samples(n_points) + 0.05f * torch::randn({n_points, 3});
    s.points = torch::minimum(torch::maximum(s.points, torch::zeros({3})),
                              torch::tensor({10.0f, 10.0f, 4.0f}));
    // Fraction of points whose fine cell has all 8 (or any) corners allocated:
    // the same query with one feature of 1 per row sums the allocated weights.
    GridSpec one = s.grid->spec();
    for (auto& l : one.levels) l.feature_dim = 1;
    std::vector<torch::Tensor> ones;
    for (int l = 0; l < one.num_levels(); ++l) ones.push_back(torch::ones({s.grid->num_feature_rows(l), 1}));
    torch::NoGradGuard g;
    const torch::Tensor w = higs::grid_query(s.points, one, ones, s.grid->indices()).select(1, 1);
    s.hit_all8 = (w > 1 - 1e-5).to(torch::kFloat64).mean().item<double>();
    s.hit_any = (w > 0).to(torch::kFloat64).mean().item<double>();
  }
  s.weights = torch::randn({n_points, s.grid->spec().total_feature_dim()});
  return s;
}

// One forward + backward of the chosen variant; points_grad = false is the
// mapping case (gradients to the features only).
void pass(Scene& s, bool fused, const torch::Tensor& points, bool points_grad = true) {
  for (auto& p : s.grid->parameters()) p.mutable_grad() = torch::Tensor();
  torch::Tensor p = points.detach().requires_grad_(points_grad);
  const torch::Tensor out = fused ? s.grid->query(p)
                                  : higs::grid_query_reference(p, s.grid->spec(), s.grid->features(),
                                                               s.grid->indices());
  (out * s.weights.slice(0, 0, points.size(0))).sum().backward();
}

using higs::bench::median;
using higs::bench::seconds_since;

struct Timing {
  double train_s, forward_s, features_only_s;
};

Timing time_variant(Scene& s, bool fused, int repeats) {
  pass(s, fused, s.points);  // warm-up
  std::vector<double> train, fwd, feat;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    pass(s, fused, s.points);
    train.push_back(seconds_since(t0));
    t0 = std::chrono::steady_clock::now();
    pass(s, fused, s.points, false);
    feat.push_back(seconds_since(t0));
    torch::NoGradGuard g;
    t0 = std::chrono::steady_clock::now();
    const torch::Tensor out = fused ? s.grid->query(s.points)
                                    : higs::grid_query_reference(s.points, s.grid->spec(),
                                                                 s.grid->features(), s.grid->indices());
    fwd.push_back(seconds_since(t0));
  }
  return {median(train), median(fwd), median(feat)};
}

int64_t status_kb(const char* key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::string k = std::string(key) + ":";
  while (std::getline(in, line)) {
    if (line.rfind(k, 0) == 0) return std::stoll(line.substr(k.size()));
  }
  return -1;
}

// Child mode: prints the peak resident bytes one pass adds.
int run_child(const std::string& variant, int64_t n_points) {
  const bool sparse = variant.find("sparse") != std::string::npos;
  const bool fused = variant.find("fused") != std::string::npos;
  Scene s = make_scene(sparse, n_points);
  pass(s, fused, s.points.slice(0, 0, 256));
  for (auto& p : s.grid->parameters()) p.mutable_grad() = torch::Tensor();
  { std::ofstream("/proc/self/clear_refs") << "5"; }
  const int64_t rss0 = status_kb("VmRSS");
  pass(s, fused, s.points);
  const int64_t hwm = status_kb("VmHWM");
  std::cout << "peak_bytes " << (hwm - rss0) * 1024 << std::endl;
  return 0;
}

int64_t child_peak_bytes(const std::string& variant, int64_t n_points, int threads) {
  char exe[4096];
  const ssize_t len = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (len <= 0) return -1;
  exe[len] = 0;
  const std::string cmd = std::string(exe) + " --child " + variant + " --points " +
                          std::to_string(n_points) + " --threads " + std::to_string(threads);
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return -1;
  int64_t bytes = -1;
  char buf[256];
  while (fgets(buf, sizeof(buf), f)) {
    long long b = 0;
    if (std::sscanf(buf, "peak_bytes %lld", &b) == 1) bytes = b;
  }
  pclose(f);
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fused hierarchical grid query vs tensor-op reference (forward + backward)"};
  higs::bench::BenchOptions bo;
  std::string child;
  int64_t n_points = 200000;
  int repeats = 5;
  higs::bench::add_bench_options(app, bo);
  app.add_option("--points", n_points, "query points per pass")->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "timed repeats (median)")->check(CLI::PositiveNumber);
  app.add_option("--child", child, "internal: measure peak memory of one variant")->group("");
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
    const int threads = torch::get_num_threads();
    if (!child.empty()) return run_child(child, n_points);

    Json result = {{"points", n_points}, {"threads", threads}, {"repeats", repeats}};
    std::printf("bench_query: %lld points, %d threads, median of %d\n",
                static_cast<long long>(n_points), threads, repeats);
    std::printf("%-7s %-10s %14s %14s %14s %9s %9s %10s %8s\n", "scene", "variant", "fwd+bwd pts/s",
                "feat-bwd pts/s", "fwd pts/s", "speedup", "fwd spd", "peak MB", "grid MB");
    Json targets = Json::object();
    for (const bool sparse : {false, true}) {
      const std::string name = sparse ? "sparse" : "dense";
      Scene s = make_scene(sparse, n_points);
      const Timing tf = time_variant(s, true, repeats);
      const Timing tr = time_variant(s, false, repeats);
      const int64_t mf = child_peak_bytes(name + "_fused", n_points, threads);
      const int64_t mr = child_peak_bytes(name + "_reference", n_points, threads);
      const double grid_mb = s.grid->total_memory_bytes() / 1e6;
      const double n = static_cast<double>(n_points);
      std::printf("%-7s %-10s %14.3e %14.3e %14.3e %9s %9s %10.1f %8.1f\n", name.c_str(), "fused",
                  n / tf.train_s, n / tf.features_only_s, n / tf.forward_s, "", "", mf / 1e6, grid_mb);
      std::printf("%-7s %-10s %14.3e %14.3e %14.3e %8.2fx %8.2fx %10.1f %8s\n", name.c_str(), "reference",
                  n / tr.train_s, n / tr.features_only_s, n / tr.forward_s, tr.train_s / tf.train_s,
                  tr.forward_s / tf.forward_s, mr / 1e6, "");
      if (!sparse) {
        targets["dense_fwd_bwd_8M"] = n / tf.train_s >= 8e6;
        targets["dense_fwd_bwd_5x"] = tr.train_s / tf.train_s >= 5;
        targets["dense_fwd_3x"] = tr.forward_s / tf.forward_s >= 3;
      } else {
        targets["sparse_fwd_bwd_1M"] = n / tf.train_s >= 1e6;
      }
      Json j = {{"fused_train_s", tf.train_s},     {"reference_train_s", tr.train_s},
                {"fused_forward_s", tf.forward_s}, {"reference_forward_s", tr.forward_s},
                {"fused_points_per_s", n / tf.train_s},
                {"fused_features_only_s", tf.features_only_s},
                {"reference_features_only_s", tr.features_only_s},
                {"reference_points_per_s", n / tr.train_s},
                {"forward_speedup", tr.forward_s / tf.forward_s},
                {"fused_peak_bytes", mf},          {"reference_peak_bytes", mr},
                {"grid_bytes", s.grid->total_memory_bytes()},
                {"grid_spec", s.grid->spec().to_json()}};
      if (sparse) {
        j["fraction_points_all8_fine_corners"] = s.hit_all8;
        j["fraction_points_any_fine_corner"] = s.hit_any;
        j["feature_rows"] = {s.grid->num_feature_rows(0), s.grid->num_feature_rows(1)};
        std::printf("        sparse: %.1f%% of points have all 8 fine corners allocated, %.1f%% at least one\n",
                    100 * s.hit_all8, 100 * s.hit_any);
      }
      result[name] = j;
      result[name + "_speedup"] = tr.train_s / tf.train_s;
    }
    std::printf("targets: dense fwd+bwd >= 8 Mpts/s %s, >= 5x reference %s, fwd >= 3x reference %s; "
                "sparse fwd+bwd >= 1 Mpts/s %s\n",
                targets["dense_fwd_bwd_8M"].get<bool>() ? "met" : "MISSED",
                targets["dense_fwd_bwd_5x"].get<bool>() ? "met" : "MISSED",
                targets["dense_fwd_3x"].get<bool>() ? "met" : "MISSED",
                targets["sparse_fwd_bwd_1M"].get<bool>() ? "met" : "MISSED");
    result["targets"] = targets;
    higs::bench::write_json(bo.json_file, result);
    return 0;
  });
}
