// Synthetic-world rendering speed: RGB-D frames of a 20-object room and LiDAR
// scans of the outdoor world, with the ray caster's BVH and per-object AABB
// culling against the brute-force baseline (every primitive per ray), all
// measured in the same run on the same poses.
#include <CLI/CLI.hpp>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "cli/app.h"
#include "core/synth_lidar.h"
#include "core/synth_outdoor.h"
#include "core/synth_render.h"
#include "core/synth_scene.h"
#include "core/synth_trajectory.h"

namespace {

using namespace higs;
using namespace higs::synth;

const char* accel_name(RayAccel a) {
  return a == RayAccel::kBruteForce ? "brute_force" : a == RayAccel::kAabbCulling ? "aabb_culling" : "bvh";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Row {
  std::string task, method;
  int items;
  double seconds;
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
    const std::vector<Frame> out = r.render(traj);
    const double s = seconds_since(t0);
    const torch::Tensor inst = torch::stack({out.front().instance, out.back().instance});
    const torch::Tensor depth = torch::stack({out.front().depth, out.back().depth});
    if (!ref_instance.defined()) {
      ref_instance = inst;
      ref_depth = depth;
    }
    rows.push_back({"rgbd_320x240", accel_name(a), frames, s,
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
    const std::vector<Frame> out = lidar.scan(drive);
    const double s = seconds_since(t0);
    if (!ref_points.defined()) ref_points = out.back().points;
    rows.push_back({"lidar_32x1024", accel_name(a), scans, s, torch::equal(out.back().points, ref_points)});
  }

  std::printf("scene seed %llu: %zu objects, %zu primitives; outdoor world: %zu objects; %d threads\n",
              static_cast<unsigned long long>(seed), scene.objects.size(), prims, world.objects.size(),
              torch::get_num_threads());
  std::printf("%-15s %-13s %6s %10s %10s %9s %10s\n", "task", "method", "items", "seconds", "items/s",
              "speedup", "identical");
  Json results = Json::array();
  double base = 0;
  for (const auto& r : rows) {
    if (r.method == "brute_force") base = r.seconds;
    const double speedup = base / r.seconds;
    std::printf("%-15s %-13s %6d %10.3f %10.2f %8.2fx %10s\n", r.task.c_str(), r.method.c_str(), r.items,
                r.seconds, r.items / r.seconds, speedup, r.identical ? "yes" : "NO");
    results.push_back({{"task", r.task}, {"method", r.method}, {"items", r.items}, {"seconds", r.seconds},
                       {"items_per_s", r.items / r.seconds}, {"speedup_vs_brute_force", speedup},
                       {"identical_to_brute_force", r.identical}});
  }
  const double bvh_s = rows[2].seconds * 100.0 / frames;
  std::printf("BVH: %.2f s per 100 RGB-D frames (target <= 5 s)\n", bvh_s);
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
                   {"results", results}};
    std::ofstream f(json_file);
    if (!f) throw Error("cannot write " + json_file);
    f << doc.dump(2) << "\n";
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Synthetic-world rendering benchmark (BVH / AABB culling vs brute force)", "bench_synth"};
  cli::AppState state;
  cli::init_app(app, state);
  int frames = 100, scans = 5;
  uint64_t seed = 1;
  std::string json_file;
  app.add_option("--frames", frames, "RGB-D frames (320x240) to render")->check(CLI::PositiveNumber);
  app.add_option("--scans", scans, "LiDAR scans (32 x 1024) to simulate")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "Scene seed");
  app.add_option("--json", json_file, "Write the results as JSON to this file");
  state.action = [&] { run(frames, scans, seed, json_file); };
  return cli::run_app(app, state, argc, argv);
}
