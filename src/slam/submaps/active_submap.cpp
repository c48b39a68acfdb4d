#include "slam/submaps/active_submap.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/optim/adam.h>

#include <cmath>

#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"
#include "slam/submaps/grid_growth.h"

namespace higs {
namespace {

// The frame with an identity pose: its rays stay in its own sensor frame.
Frame in_sensor_frame(const Frame& f) {
  Frame g = f;
  g.T_world_sensor = Eigen::Matrix4d::Identity();
  return g;
}

torch::Tensor transform_rows(const torch::Tensor& T, const torch::Tensor& p) {
  const auto R = T.slice(0, 0, 3).slice(1, 0, 3).to(torch::kFloat32);
  const auto t = T.slice(0, 0, 3).select(1, 3).to(torch::kFloat32);
  return torch::addmm(t, p, R.t());
}

}  // namespace

SdfSamplingConfig KeyframeMappingConfig::default_sampling() {
  SdfSamplingConfig s;
  s.rays_per_frame = 100;
  return s;
}

KeyframeMappingConfig KeyframeMappingConfig::from_json(const Json& j, const std::string& path) {
  KeyframeMappingConfig c;
  ConfigReader r(j, path);
  r.get("iterations", c.iterations);
  r.get("bootstrap_iterations", c.bootstrap_iterations);
  r.get("window", c.window);
  r.get("learning_rate", c.learning_rate);
  r.section("sampling", c.sampling);
  r.section("loss", c.loss);
  r.get("joint_window", c.joint_window);
  r.get("pose_learning_rate", c.pose_learning_rate);
  r.section("trust_region", c.trust_region);
  r.finish();
  c.validate(path);
  return c;
}

Json KeyframeMappingConfig::to_json() const {
  return {{"iterations", iterations},
          {"bootstrap_iterations", bootstrap_iterations},
          {"window", window},
          {"learning_rate", learning_rate},
          {"sampling", sampling.to_json()},
          {"loss", loss.to_json()},
          {"joint_window", joint_window},
          {"pose_learning_rate", pose_learning_rate},
          {"trust_region", trust_region.to_json()}};
}

void KeyframeMappingConfig::validate(const std::string& path) const {
  config_require(iterations >= 0, config_key_path(path, "iterations"), "must be >= 0", iterations);
  config_require(bootstrap_iterations >= 0, config_key_path(path, "bootstrap_iterations"), "must be >= 0",
                 bootstrap_iterations);
  config_require(window >= 1, config_key_path(path, "window"), "must be >= 1", window);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, config_key_path(path, "learning_rate"),
                 "must be > 0", learning_rate);
  sampling.validate(config_key_path(path, "sampling"));
  loss.validate(config_key_path(path, "loss"));
  config_require(std::isfinite(pose_learning_rate) && pose_learning_rate > 0,
                 config_key_path(path, "pose_learning_rate"), "must be > 0", pose_learning_rate);
  trust_region.validate(config_key_path(path, "trust_region"));
}

SubmapConfig SubmapConfig::from_json(const Json& j, const std::string& path) {
  SubmapConfig c;
  ConfigReader r(j, path);
  r.get("anchor", c.anchor);
  r.get("keyframes_per_submap", c.keyframes_per_submap);
  r.get("max_extent_m", c.max_extent_m);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.get("observed_voxel_m", c.observed_voxel_m);
  r.get("bounds_points", c.bounds_points);
  r.finish();
  c.validate(path);
  return c;
}

Json SubmapConfig::to_json() const {
  return {{"anchor", anchor},
          {"keyframes_per_submap", keyframes_per_submap},
          {"max_extent_m", max_extent_m},
          {"grid", grid.to_json()},
          {"init", init.to_json()},
          {"observed_voxel_m", observed_voxel_m},
          {"bounds_points", bounds_points}};
}

void SubmapConfig::validate(const std::string& path) const {
  config_require(anchor == "position" || anchor == "pose", config_key_path(path, "anchor"),
                 "must be \"position\" or \"pose\"", anchor);
  config_require(keyframes_per_submap >= 1, config_key_path(path, "keyframes_per_submap"), "must be >= 1",
                 keyframes_per_submap);
  config_require(std::isfinite(max_extent_m) && max_extent_m > 0, config_key_path(path, "max_extent_m"),
                 "must be > 0", max_extent_m);
  grid.validate(config_key_path(path, "grid"));
  init.validate(config_key_path(path, "init"));
  config_require(std::isfinite(observed_voxel_m) && observed_voxel_m >= 0,
                 config_key_path(path, "observed_voxel_m"), "must be >= 0 (0 = finest level voxel)",
                 observed_voxel_m);
  config_require(bounds_points > 0, config_key_path(path, "bounds_points"), "must be > 0", bounds_points);
}

ActiveSubmap::ActiveSubmap(const Frame& first, const Eigen::Matrix4d& T_world_sensor, SdfDecoder decoder,
                           const SubmapConfig& submap, const KeyframeMappingConfig& mapping, uint64_t seed)
    : c_(submap),
      mc_(mapping),
      decoder_(std::move(decoder)),
      T_world_submap_(Eigen::Matrix4d::Identity()),
      rays_(mapping.sampling.min_depth_m, mapping.sampling.max_depth_m),
      gen_(at::make_generator<at::CPUGeneratorImpl>(seed)) {
  c_.validate("slam.submaps");
  mc_.validate("slam.mapping");
  decoder_->eval();
  for (auto& p : decoder_->parameters()) p.set_requires_grad(false);
  if (c_.anchor == "pose") {
    T_world_submap_ = T_world_sensor;
  } else {
    T_world_submap_.topRightCorner<3, 1>() = T_world_sensor.topRightCorner<3, 1>();
  }
  const Eigen::Matrix4d T_sk = T_world_submap_.inverse() * T_world_sensor;
  RayBank one(rays_.min_depth_m(), rays_.max_depth_m());
  one.add_frame(in_sensor_frame(first));
  if (one.num_rays() == 0) {
    throw Error("frame " + std::to_string(first.index) + " has no valid depth to start a submap with");
  }
  const GridSpec spec =
      build_grid_spec(transform_rows(to_tensor(T_sk), one.surface_points(c_.bounds_points, seed)), c_.grid);
  if (decoder_->config().input_dim != spec.total_feature_dim()) {
    throw Error("submap: the decoder takes " + std::to_string(decoder_->config().input_dim) +
                " features but the grid levels give " + std::to_string(spec.total_feature_dim()));
  }
  torch::manual_seed(seed);
  grid_ = HierarchicalGrid(spec, c_.init);
  const double obs_voxel = c_.observed_voxel_m > 0 ? c_.observed_voxel_m : spec.levels.back().voxel_size_m;
  observed_ = std::make_unique<ObservedGridBuilder>(spec, obs_voxel);
  rebuild_optimizer();
  rays_.add_frame(in_sensor_frame(first));
  T_submap_keyframe_.push_back(T_sk);
  keyframe_frames_.push_back(first.index);
}

ActiveSubmap::~ActiveSubmap() = default;

void ActiveSubmap::rebuild_optimizer() {
  // A grown grid has new parameter tensors; Adam's moments start again.
  opt_ = std::make_unique<torch::optim::Adam>(grid_->parameters(), torch::optim::AdamOptions(mc_.learning_rate));
}

bool ActiveSubmap::covers_or_grows(const torch::Tensor& points_submap) {
  const auto p = points_submap.to(torch::kFloat64);
  const auto lo_t = std::get<0>(p.min(0)), hi_t = std::get<0>(p.max(0));
  Eigen::Vector3d lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = lo_t[a].item<double>() - c_.grid.margin_m;
    hi[a] = hi_t[a].item<double>() + c_.grid.margin_m;
  }
  const GridSpec next = grown_spec(grid_->spec(), lo, hi);
  if (next == grid_->spec()) return true;
  for (int a = 0; a < 3; ++a) {
    if (next.bounds_max[a] - next.bounds_min[a] > c_.max_extent_m + 1e-9) return false;
  }
  grid_ = grow_grid(grid_, next, c_.init);
  observed_->regrid(next);
  rebuild_optimizer();
  ++growths_;
  return true;
}

bool ActiveSubmap::add_keyframe(const Frame& frame, const Eigen::Matrix4d& T_world_sensor) {
  if (num_keyframes() >= c_.keyframes_per_submap) return false;
  const Frame f = in_sensor_frame(frame);
  RayBank one(rays_.min_depth_m(), rays_.max_depth_m());
  one.add_frame(f);
  if (one.num_rays() == 0) return true;  // nothing to map; the submap stays as it is
  const Eigen::Matrix4d T_sk = T_world_submap_.inverse() * T_world_sensor;
  const auto pts = transform_rows(to_tensor(T_sk), one.surface_points(c_.bounds_points, uint64_t(frame.index)));
  if (!covers_or_grows(pts)) return false;
  rays_.add_frame(f);
  T_submap_keyframe_.push_back(T_sk);
  keyframe_frames_.push_back(frame.index);
  return true;
}

torch::Tensor ActiveSubmap::keyframe_to_submap() const { return to_tensor(T_submap_keyframe_); }

double ActiveSubmap::map(int iterations) {
  if (iterations <= 0 || rays_.num_rays() == 0) return 0.0;
  const int64_t K = num_keyframes();
  const int64_t latest = K - 1;
  const int64_t history = std::min<int64_t>(mc_.window - 1, K - 1);
  auto draw_window = [&] {
    auto ids = torch::full({1}, latest, torch::kInt64);
    if (history > 0) ids = torch::cat({ids, torch::randperm(K - 1, gen_, torch::kInt64).slice(0, 0, history)});
    return ids;
  };
  const torch::Tensor T_sk = keyframe_to_submap();
  // joint_window: one window for all iterations, its pose corrections eps
  // (row 0 of the submap, the anchor, held at zero by the mask).
  const bool joint = mc_.joint_window && K > 1;
  torch::Tensor fixed_ids, eps, eps_mask;
  std::unique_ptr<torch::optim::Adam> pose_opt;
  if (joint) {
    fixed_ids = draw_window();
    eps = torch::zeros({fixed_ids.size(0), 6}, torch::dtype(torch::kFloat64).requires_grad(true));
    eps_mask = (fixed_ids != 0).to(torch::kFloat64).unsqueeze(1);
    pose_opt = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{eps},
                                                    torch::optim::AdamOptions(mc_.pose_learning_rate));
  }
  auto slot_of = torch::full({K}, -1, torch::kInt64);
  double cost_sum = 0;
  for (int it = 0; it < iterations; ++it) {
    const auto ids = joint ? fixed_ids : draw_window();
    slot_of.index_put_({ids}, torch::arange(ids.size(0), torch::kInt64));
    const SdfSamples s = sample_sdf_rays(rays_, ids, mc_.sampling, gen_);
    torch::Tensor T_w = T_sk.index_select(0, ids);
    if (joint) T_w = corrected_pose(T_w, eps * eps_mask);
    const auto slot = slot_of.index_select(0, s.frame);
    const auto R = T_w.slice(1, 0, 3).slice(2, 0, 3).to(torch::kFloat32).index_select(0, slot);
    const auto t = T_w.slice(1, 0, 3).select(2, 3).to(torch::kFloat32).index_select(0, slot);
    const auto p = torch::matmul(R, s.points.unsqueeze(2)).squeeze(2) + t;
    opt_->zero_grad();
    if (pose_opt) pose_opt->zero_grad();
    auto cost = sdf_loss(decoder_->forward(grid_->query(p)), s.bound, mc_.loss).total;
    cost_sum += cost.item<double>();
    if (joint) cost = cost + trust_region_cost(eps * eps_mask, mc_.trust_region).to(cost.dtype());
    cost.backward();
    opt_->step();
    if (pose_opt) pose_opt->step();
    observed_->add(p.detach());
  }
  if (joint) {
    const auto T_new = corrected_pose(T_sk.index_select(0, fixed_ids), (eps * eps_mask).detach());
    const auto poses = to_eigen_matrix4_batch(T_new);
    for (int64_t w = 0; w < fixed_ids.size(0); ++w) {
      T_submap_keyframe_[size_t(fixed_ids[w].item<int64_t>())] = poses[size_t(w)];
    }
  }
  return cost_sum / iterations;
}

TrackingResult ActiveSubmap::track(const FrameSamples& samples, const Eigen::Matrix4d& T_hat,
                                   const TrackingConfig& config) {
  std::vector<bool> was(size_t(grid_->num_levels()));
  for (int l = 0; l < grid_->num_levels(); ++l) was[size_t(l)] = grid_->level_frozen(l), grid_->set_level_frozen(l, true);
  const torch::Tensor T_sw = to_tensor(Eigen::Matrix4d(T_world_submap_.inverse()));
  const WorldSdf sdf = [&](const torch::Tensor& p) { return decoder_->forward(grid_->query(transform_rows(T_sw, p))); };
  // Only samples that fall (at the guess) into cells the submap has seen:
  // elsewhere in the box the features are still their random start, whose
  // smooth but wrong field would pull the pose.
  const auto at_guess = transform_rows(to_tensor(Eigen::Matrix4d(T_world_submap_.inverse() * T_hat)), samples.points_sensor);
  const auto keep = observed_->visited(at_guess).nonzero().squeeze(1);
  FrameSamples seen = samples;
  if (keep.size(0) >= std::max<int64_t>(64, samples.bound.size(0) / 10)) {
    seen = {samples.points_sensor.index_select(0, keep), samples.bound.index_select(0, keep),
            samples.kind.index_select(0, keep)};
  }
  TrackingResult r;
  try {
    r = track_frame(sdf, seen, T_hat, config);
  } catch (...) {
    for (int l = 0; l < grid_->num_levels(); ++l) grid_->set_level_frozen(l, was[size_t(l)]);
    throw;
  }
  for (int l = 0; l < grid_->num_levels(); ++l) grid_->set_level_frozen(l, was[size_t(l)]);
  return r;
}

std::vector<Eigen::Matrix4d> ActiveSubmap::keyframe_poses() const {
  std::vector<Eigen::Matrix4d> out;
  for (const auto& T : T_submap_keyframe_) out.push_back(T_world_submap_ * T);
  return out;
}

SdfSubmap ActiveSubmap::finish() const {
  return {SdfField(grid_, decoder_, T_world_submap_), observed_->build()};
}

}  // namespace higs
