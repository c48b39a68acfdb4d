// Synthetic-world rendering speed: RGB-D frames of a 20-object room and LiDAR
// scans of the outdoor world, with the ray caster's BVH and per-object AABB
// culling against the brute-force baseline (every primitive per ray), all
// measured in the same run on the same poses.
#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "bench_util.h"
#include "cli/common/app.h"
#include "core/synth/lidar.h"
#include "core/synth/outdoor.h"
#include "core/synth/render.h"
#include "core/synth/scene.h"
#include "core/synth/trajectory.h"

namespace {

using namespace higs;
using namespace higs::synth;

const char* accel_name(RayAccel a) {
  return a == RayAccel::kBruteForce ? "brute_force" : a == RayAccel::kAabbCulling ? "aabb_culling" : "bvh";
}

using bench::cpu_seconds;
using bench::seconds_since;

struct Row {
  std::string task, method;
  int items;
  double seconds;
  double cpu_s;
  bool identical;
};

void run(int frames, int scans, uint64_t seed, const std::string& json_file) {
  IndoorSceneConfig sc;
  sc.min_objects = sc.max_objects = 20;
  const IndoorScene scene = generate_indoor_scene(seed, sc);
  size_t prims = 0;
  for (const auto& o : scene.objects) prims += o.parts.size();
  TrajectoryConfig tc;
  tc.num_poses = frames;
  const Trajectory traj = generate_trajectory(scene, tc, seed);
  std::vector<Row> rows;
  torch::Tensor ref_instance, ref_depth;
  for (RayAccel a : {RayAccel::kBruteForce, RayAccel::kAabbCulling, RayAccel::kBvh}) {
    const RgbdRenderer r(scene, RgbdRenderConfig{}, a);
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    const std::vector<Frame> out = r.render(traj);
    const double s = seconds_since(t0), c = cpu_seconds() - c0;
    const torch::Tensor inst = torch::stack({out.front().instance, out.back().instance});
    const torch::Tensor depth = torch::stack({out.front().depth, out.back().depth});
    if (!ref_instance.defined()) {
      ref_instance = inst;
      ref_depth = depth;
    }
    rows.push_back({"rgbd_320x240", accel_name(a), frames, s, c,
                    torch::equal(inst, ref_instance) && torch::equal(depth, ref_depth)});
  }
  const OutdoorWorld world = generate_outdoor_world(seed);
  StreetTrajectoryConfig st;
  st.num_poses = scans;
  const Trajectory drive = street_trajectory(world, st);
  const SynthGeometry g = make_outdoor_geometry(world);
  torch::Tensor ref_points;
  for (RayAccel a : {RayAccel::kBruteForce, RayAccel::kBvh}) {
    const LidarSimulator lidar(g, LidarConfig{}, a);
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    const std::vector<Frame> out = lidar.scan(drive);
    const double s = seconds_since(t0), c = cpu_seconds() - c0;
    if (!ref_points.defined()) ref_points = out.back().points;
    rows.push_back({"lidar_32x1024", accel_name(a), scans, s, c, torch::equal(out.back().points, ref_points)});
  }

  std::printf("scene seed %llu: %zu objects, %zu primitives; outdoor world: %zu objects; %d threads\n",
              static_cast<unsigned long long>(seed), scene.objects.size(), prims, world.objects.size(),
              torch::get_num_threads());
  std::printf("%-15s %-13s %6s %9s %9s %9s %9s %10s\n", "task", "method", "items", "wall_s", "cpu_s",
              "items/s", "speedup", "identical");
  Json results = Json::array();
  double base = 0;
  for (const auto& r : rows) {
    // Speed-up by CPU time: robust to other processes sharing the cores.
    if (r.method == "brute_force") base = r.cpu_s;
    const double speedup = base / r.cpu_s;
    std::printf("%-15s %-13s %6d %9.3f %9.3f %9.2f %8.2fx %10s\n", r.task.c_str(), r.method.c_str(),
                r.items, r.seconds, r.cpu_s, r.items / r.seconds, speedup, r.identical ? "yes" : "NO");
    results.push_back({{"task", r.task}, {"method", r.method}, {"items", r.items}, {"seconds", r.seconds},
                       {"cpu_seconds", r.cpu_s},
                       {"items_per_s", r.items / r.seconds}, {"speedup_vs_brute_force", speedup},
                       {"identical_to_brute_force", r.identical}});
  }
  const double bvh_s = rows[2].seconds * 100.0 / frames;
  const double bvh_cpu = rows[2].cpu_s * 100.0 / frames;
  const int threads = torch::get_num_threads();
  std::printf("BVH, 100 RGB-D frames: %.2f s wall, %.2f s CPU = %.2f s on %d idle cores (target <= 5 s)\n",
              bvh_s, bvh_cpu, bvh_cpu / threads, threads);
  if (!json_file.empty()) {
    const Json doc{{"benchmark", "synth"},
                   {"seed", seed},
                   {"objects", scene.objects.size()},
                   {"primitives", prims},
                   {"outdoor_objects", world.objects.size()},
                   {"threads", torch::get_num_threads()},
                   {"width", 320},
                   {"height", 240},
                   {"seconds_per_100_frames_bvh", bvh_s},
                   {"cpu_seconds_per_100_frames_bvh", bvh_cpu},
                   {"results", results}};
    bench::write_json(json_file, doc);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Synthetic-world rendering benchmark (BVH / AABB culling vs brute force)", "bench_synth"};
  bench::BenchOptions bo;
  bench::add_bench_options(app, bo);
  int frames = 100, scans = 5;
  uint64_t seed = 1;
  app.add_option("--frames", frames, "RGB-D frames (320x240) to render")->check(CLI::PositiveNumber);
  app.add_option("--scans", scans, "LiDAR scans (32 x 1024) to simulate")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "Scene seed");
  return bench::run_bench(app, bo, argc, argv, [&] {
    run(frames, scans, seed, bo.json_file);
    return 0;
  });
}
