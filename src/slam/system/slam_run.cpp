#include "slam/system/slam_run.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <map>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/geometry/eigen_bridge.h"
#include "models/fields/sdf_map_mesh.h"
#include "slam/sdf/ray_bank.h"

namespace higs {
namespace {

// Frames to process: every frame_stride-th, at most max_frames.
int64_t frames_to_use(const Dataset& ds, int64_t stride, int64_t max_frames) {
  int64_t n = (ds.size() + stride - 1) / stride;
  if (max_frames > 0) n = std::min(n, max_frames);
  if (n == 0) throw Error("dataset '" + ds.name() + "' has no frames");
  return n;
}

const std::vector<Eigen::Matrix4d>* reference_poses(const Dataset& ds) {
  const GroundTruth* gt = ds.ground_truth();
  if (!gt || int64_t(gt->T_world_sensor.size()) != ds.size()) return nullptr;
  return &gt->T_world_sensor;
}

// Frames per second and the real-time factor (dataset time / processing time).
void add_rates(Json& m, const Trajectory& t, double processing_s) {
  const double n = double(t.size());
  m["fps"] = processing_s > 0 ? n / processing_s : 0.0;
  double span = t.size() > 1 ? t.timestamps_s.back() - t.timestamps_s.front() : 0.0;
  if (t.size() > 1 && span > 0) span += span / (n - 1);  // one frame period for the last frame
  m["real_time_factor"] = span > 0 && processing_s > 0 ? Json(span / processing_s) : Json(nullptr);
}

}  // namespace

SlamRunConfig SlamRunConfig::from_json(const Json& j, const std::string& path) {
  SlamRunConfig c;
  ConfigReader r(j, path);
  c.slam.read(r);
  r.get("mesh_voxel_m", c.mesh_voxel_m);
  r.get("max_frames", c.max_frames);
  r.get("frame_stride", c.frame_stride);
  r.get("eval_observed_points", c.eval_observed_points);
  r.section("metrics", c.metrics);
  r.section("rpe", c.rpe);
  r.finish();
  c.validate(path);
  return c;
}

Json SlamRunConfig::to_json() const {
  Json j = {{"mesh_voxel_m", mesh_voxel_m},
            {"max_frames", max_frames},
            {"frame_stride", frame_stride},
            {"eval_observed_points", eval_observed_points},
            {"metrics", metrics.to_json()},
            {"rpe", rpe.to_json()}};
  slam.write(j);
  return j;
}

void SlamRunConfig::validate(const std::string& path) const {
  slam.validate(path);
  config_require(std::isfinite(mesh_voxel_m) && mesh_voxel_m > 0, config_key_path(path, "mesh_voxel_m"),
                 "must be > 0", mesh_voxel_m);
  config_require(max_frames >= 0, config_key_path(path, "max_frames"), "must be >= 0 (0 = all)", max_frames);
  config_require(frame_stride > 0, config_key_path(path, "frame_stride"), "must be > 0", frame_stride);
  config_require(eval_observed_points > 0, config_key_path(path, "eval_observed_points"), "must be > 0",
                 eval_observed_points);
  metrics.validate(config_key_path(path, "metrics"));
  rpe.validate(config_key_path(path, "rpe"));
}

Json trajectory_accuracy(const Trajectory& ref, const Trajectory& est, const RpeConfig& rpe) {
  if (ref.size() != est.size()) throw Error("trajectory_accuracy: trajectories differ in length");
  Json j;
  if (ref.size() >= 3) {
    j["ate"] = compute_ate(ref.T_world_sensor, est.T_world_sensor, AlignMode::kSe3).to_json();
  } else {
    j["ate"] = compute_ate(ref.T_world_sensor, est.T_world_sensor, AlignMode::kNone).to_json();
  }
  j["ate"]["align"] = ref.size() >= 3 ? "se3" : "none";
  if (ref.size() >= 2) j["rpe"] = compute_rpe(ref.T_world_sensor, est.T_world_sensor, rpe).to_json();
  return j;
}

SlamRunResult run_slam(const Dataset& ds, SdfDecoder decoder, const SlamRunConfig& c, const std::string& odometry,
                       const SubmapAlignmentConfig* align) {
  c.validate("slam_run");
  const auto t_start = Clock::now();
  SlamRunResult out;
  const int64_t n = frames_to_use(ds, c.frame_stride, c.max_frames);
  const auto* ref = reference_poses(ds);
  LocalSlam slam(decoder, c.slam, make_odometry_source(odometry, ds, c.slam.odometry));

  // Keyframe depth points (sensor frame) define the evaluation region.
  std::vector<torch::Tensor> kf_points;
  std::vector<int64_t> kf_frames;
  // At most ~2 x eval_observed_points in all (subsampled to it at the end).
  const int64_t per_kf = std::clamp<int64_t>(2 * c.eval_observed_points / n, 1000, c.eval_observed_points);
  double load_s = 0;
  {
    Progress progress("slam", n);
    for (int64_t k = 0; k < n; ++k) {
      auto t0 = Clock::now();
      const Frame f = ds.frame(k * c.frame_stride);
      load_s += seconds_since(t0);
      const SlamFrameRecord& r = slam.process(f);
      if (r.keyframe) {
        Frame g = f;
        g.T_world_sensor = Eigen::Matrix4d::Identity();
        RayBank b(c.slam.mapping.sampling.min_depth_m, c.slam.mapping.sampling.max_depth_m);
        b.add_frame(g);
        if (b.num_rays() > 0) {
          kf_points.push_back(b.surface_points(per_kf, uint64_t(f.index)));
          kf_frames.push_back(f.index);
        }
      }
      char note[96];
      const double proc = slam.timings().processing_s();
      std::snprintf(note, sizeof(note), "%.1f fps, submap %d", proc > 0 ? double(k + 1) / proc : 0.0,
                    slam.active_submap());
      progress.set_note(note);
      progress.advance();
    }
    progress.finish();
  }
  out.map = slam.finish();
  out.frames = slam.frames();
  double align_s = 0;
  if (align && out.map.num_submaps() > 1) {
    const auto ta = Clock::now();
    out.alignment = align_submaps(out.map, *align);
    for (auto& r : out.frames) {
      const size_t u = size_t(r.submap);
      r.T_world_sensor = out.alignment->aligned[u] * out.alignment->initial[u].inverse() * r.T_world_sensor;
    }
    out.map = with_submap_poses(out.map, out.alignment->aligned);
    align_s = seconds_since(ta);
  }
  for (const auto& r : out.frames) {
    out.estimate.timestamps_s.push_back(r.timestamp_s);
    out.estimate.T_world_sensor.push_back(r.T_world_sensor);
    out.odometry.timestamps_s.push_back(r.timestamp_s);
    out.odometry.T_world_sensor.push_back(r.T_world_odometry);
    if (ref) {
      out.reference.timestamps_s.push_back(r.timestamp_s);
      out.reference.T_world_sensor.push_back((*ref)[size_t(r.index)]);
    }
  }
  const SlamTimings& tm = slam.timings();
  Json& m = out.metrics;
  Json timings = tm.to_json();
  timings["load_s"] = load_s;
  if (out.alignment) timings["alignment_s"] = align_s;

  auto t0 = Clock::now();
  MarchingCubesConfig mc;
  mc.voxel_size_m = c.mesh_voxel_m;
  out.mesh = extract_sdf_map_mesh(out.map, mc);
  timings["meshing_s"] = seconds_since(t0);

  const GroundTruth* gt = ds.ground_truth();
  if (gt && gt->mesh && gt->mesh->num_vertices() > 0 && !kf_points.empty()) {
    t0 = Clock::now();
    // Keyframe points placed with the reference poses (else the estimate).
    std::map<int64_t, Eigen::Matrix4d> est_pose;
    for (const auto& r : out.frames) est_pose[r.index] = r.T_world_sensor;
    std::vector<torch::Tensor> world;
    for (size_t i = 0; i < kf_points.size(); ++i) {
      const Eigen::Matrix4d T = ref ? (*ref)[size_t(kf_frames[i])] : est_pose[kf_frames[i]];
      const auto Tt = to_tensor(T, torch::kFloat32);
      world.push_back(torch::addmm(Tt.slice(0, 0, 3).select(1, 3), kf_points[i], Tt.slice(0, 0, 3).slice(1, 0, 3).t()));
    }
    auto region = torch::cat(world);
    if (region.size(0) > c.eval_observed_points) {
      auto gen = at::make_generator<at::CPUGeneratorImpl>(c.slam.seed + 1);
      region = region.index_select(0, torch::randperm(region.size(0), gen, torch::kInt64).slice(0, 0, c.eval_observed_points));
    }
    const ReconstructionMetrics r = evaluate_mesh_observed(out.mesh, *gt->mesh, c.metrics, region);
    timings["evaluation_s"] = seconds_since(t0);
    r.write_summary(m);
  }
  if (ref) {
    const Json est = trajectory_accuracy(out.reference, out.estimate, c.rpe);
    const Json odo = trajectory_accuracy(out.reference, out.odometry, c.rpe);
    m["ate"] = est["ate"];
    if (est.contains("rpe")) m["rpe"] = est["rpe"];
    m["odometry_ate"] = odo["ate"];
    if (odo.contains("rpe")) m["odometry_rpe"] = odo["rpe"];
  }
  m["frames"] = n;
  m["keyframes"] = tm.keyframes;
  m["submaps"] = out.map.num_submaps();
  if (out.alignment) m["alignment"] = out.alignment->to_json();
  m["odometry"] = odometry;
  m["tracking"] = c.slam.track_frames;
  add_rates(m, out.estimate, tm.processing_s());
  m["tracking_ms_per_frame"] = tm.tracked_frames > 0 ? 1e3 * tm.tracking_s / double(tm.tracked_frames) : 0.0;
  m["mapping_ms_per_keyframe"] = tm.keyframes > 0 ? 1e3 * tm.mapping_s / double(tm.keyframes) : 0.0;
  m["map_bytes"] = out.map.grid_bytes();
  m["mesh_faces"] = out.mesh.num_faces();
  Json subs = Json::array();
  for (const auto& s : out.map.submaps) {
    const auto& spec = s.field->grid()->spec();
    subs.push_back({{"grid", spec.to_json()}, {"grid_bytes", s.field->grid()->total_memory_bytes()}});
  }
  m["submap_grids"] = subs;
  timings["total_s"] = seconds_since(t_start);
  m["timings_s"] = timings;
  out.map.info = {{"dataset", ds.name()}, {"frames", n}, {"odometry", odometry}, {"config", c.to_json()}};
  return out;
}

LocalizeConfig LocalizeConfig::from_json(const Json& j, const std::string& path) {
  LocalizeConfig c;
  ConfigReader r(j, path);
  r.section("tracking", c.tracking);
  r.get("relocalise_iterations", c.relocalise_iterations);
  r.get("relocalise_learning_rate", c.relocalise_learning_rate);
  r.get("relocalise_radius_m", c.relocalise_radius_m);
  r.section("odometry", c.odometry);
  r.get("max_frames", c.max_frames);
  r.get("frame_stride", c.frame_stride);
  r.get("seed", c.seed);
  r.section("rpe", c.rpe);
  r.finish();
  c.validate(path);
  return c;
}

Json LocalizeConfig::to_json() const {
  return {{"tracking", tracking.to_json()},
          {"relocalise_iterations", relocalise_iterations},
          {"relocalise_learning_rate", relocalise_learning_rate},
          {"relocalise_radius_m", relocalise_radius_m},
          {"odometry", odometry.to_json()}, {"max_frames", max_frames},
          {"frame_stride", frame_stride},   {"seed", seed},                   {"rpe", rpe.to_json()}};
}

void LocalizeConfig::validate(const std::string& path) const {
  tracking.validate(config_key_path(path, "tracking"));
  config_require(relocalise_iterations >= 0, config_key_path(path, "relocalise_iterations"), "must be >= 0",
                 relocalise_iterations);
  config_require(std::isfinite(relocalise_learning_rate) && relocalise_learning_rate > 0,
                 config_key_path(path, "relocalise_learning_rate"), "must be > 0", relocalise_learning_rate);
  config_require(std::isfinite(relocalise_radius_m) && relocalise_radius_m >= 0,
                 config_key_path(path, "relocalise_radius_m"), "must be >= 0", relocalise_radius_m);
  odometry.validate(config_key_path(path, "odometry"));
  config_require(max_frames >= 0, config_key_path(path, "max_frames"), "must be >= 0 (0 = all)", max_frames);
  config_require(frame_stride > 0, config_key_path(path, "frame_stride"), "must be > 0", frame_stride);
  rpe.validate(config_key_path(path, "rpe"));
}

LocalizeResult run_localization(const Dataset& ds, const SdfMap& map, const LocalizeConfig& c,
                                const std::string& odometry, const std::optional<Eigen::Matrix4d>& initial_pose) {
  c.validate("localize");
  if (initial_pose && !is_rigid(*initial_pose, 1e-4)) {
    throw Error("localize: the initial pose is not a finite rigid transform");
  }
  const auto t_start = Clock::now();
  const int64_t n = frames_to_use(ds, c.frame_stride, c.max_frames);
  const auto* ref = reference_poses(ds);
  auto source = make_odometry_source(odometry, ds, c.odometry);
  FusedSdfField field = map.fused();
  field->eval();
  for (auto& p : field->parameters()) p.set_requires_grad(false);
  const WorldSdf sdf = [&field](const torch::Tensor& p) { return field->forward(p); };

  LocalizeResult out;
  double load_s = 0, odometry_s = 0, tracking_s = 0;
  int64_t iterations = 0;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  Progress progress("localize", n);
  for (int64_t k = 0; k < n; ++k) {
    auto t0 = Clock::now();
    const Frame f = ds.frame(k * c.frame_stride);
    load_s += seconds_since(t0);
    t0 = Clock::now();
    const Eigen::Matrix4d motion = source->motion(f, f.index);
    odometry_s += seconds_since(t0);
    const Eigen::Matrix4d T_hat = k == 0 ? (initial_pose ? *initial_pose : source->start_pose(f)) : T * motion;
    if (k == 0 && !is_rigid(T_hat, 1e-4)) throw Error("localize: the start pose is not a finite rigid transform");
    t0 = Clock::now();
    const FrameSamples s = sample_frame(f, c.tracking.sampling, c.seed * 7919ULL + uint64_t(f.index));
    TrackingConfig tc = c.tracking;
    if (k == 0) {
      tc.iterations = c.relocalise_iterations;
      tc.learning_rate = c.relocalise_learning_rate;
      tc.trust_region.radius_m = c.relocalise_radius_m;
    }
    const TrackingResult r = track_frame(sdf, s, T_hat, tc);
    tracking_s += seconds_since(t0);
    iterations += r.iterations;
    T = r.T_world_sensor;
    source->observe_estimate(T);
    out.estimate.timestamps_s.push_back(f.timestamp_s);
    out.estimate.T_world_sensor.push_back(T);
    if (ref) {
      out.reference.timestamps_s.push_back(f.timestamp_s);
      out.reference.T_world_sensor.push_back((*ref)[size_t(f.index)]);
    }
    progress.advance();
  }
  progress.finish();
  Json& m = out.metrics;
  if (ref) {
    const Json acc = trajectory_accuracy(out.reference, out.estimate, c.rpe);
    m["ate"] = acc["ate"];
    if (acc.contains("rpe")) m["rpe"] = acc["rpe"];
    // Localisation answers in the map's frame: the error without alignment matters.
    m["ate_unaligned"] = compute_ate(out.reference.T_world_sensor, out.estimate.T_world_sensor, AlignMode::kNone).to_json();
  }
  m["frames"] = n;
  m["odometry"] = odometry;
  add_rates(m, out.estimate, odometry_s + tracking_s);
  m["tracking_ms_per_frame"] = 1e3 * tracking_s / double(n);
  m["tracking_iterations_per_frame"] = double(iterations) / double(n);
  m["timings_s"] = {{"load_s", load_s}, {"odometry_s", odometry_s}, {"tracking_s", tracking_s},
                    {"total_s", seconds_since(t_start)}};
  return out;
}

}  // namespace higs
