#include "slam/tracking/frame_tracker.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/optim/adam.h>

#include <cmath>

#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"
#include "slam/sdf/ray_bank.h"

namespace higs {

SdfSamplingConfig TrackingConfig::default_sampling() {
  SdfSamplingConfig s;
  s.rays_per_frame = 600;
  s.stratified_samples = 0;
  s.surface_samples = 4;
  s.surface_sigma_m = 0.05;
  return s;
}

TrackingConfig TrackingConfig::from_json(const Json& j, const std::string& path) {
  TrackingConfig c;
  ConfigReader r(j, path);
  r.get("iterations", c.iterations);
  r.get("min_iterations", c.min_iterations);
  r.get("learning_rate", c.learning_rate);
  r.get("final_lr_factor", c.final_lr_factor);
  r.get("convergence_m", c.convergence_m);
  r.section("sampling", c.sampling);
  r.section("loss", c.loss);
  r.section("trust_region", c.trust_region);
  r.finish();
  c.validate(path);
  return c;
}

Json TrackingConfig::to_json() const {
  return {{"iterations", iterations},         {"min_iterations", min_iterations},
          {"learning_rate", learning_rate},   {"final_lr_factor", final_lr_factor},
          {"convergence_m", convergence_m},
          {"sampling", sampling.to_json()},   {"loss", loss.to_json()},
          {"trust_region", trust_region.to_json()}};
}

void TrackingConfig::validate(const std::string& path) const {
  config_require(iterations >= 0, config_key_path(path, "iterations"), "must be >= 0", iterations);
  config_require(min_iterations >= 0, config_key_path(path, "min_iterations"), "must be >= 0",
                 min_iterations);
  config_require(std::isfinite(learning_rate) && learning_rate > 0,
                 config_key_path(path, "learning_rate"), "must be > 0", learning_rate);
  config_require(std::isfinite(final_lr_factor) && final_lr_factor > 0 && final_lr_factor <= 1,
                 config_key_path(path, "final_lr_factor"), "must be in (0, 1]", final_lr_factor);
  config_require(std::isfinite(convergence_m) && convergence_m >= 0,
                 config_key_path(path, "convergence_m"), "must be >= 0", convergence_m);
  sampling.validate(config_key_path(path, "sampling"));
  loss.validate(config_key_path(path, "loss"));
  trust_region.validate(config_key_path(path, "trust_region"));
}

FrameSamples sample_frame(const Frame& frame, const SdfSamplingConfig& sampling, uint64_t seed) {
  Frame f = frame;  // tensors shared; the pose becomes the identity
  f.T_world_sensor = Eigen::Matrix4d::Identity();
  RayBank bank(sampling.min_depth_m, sampling.max_depth_m);
  bank.add_frame(f);
  if (bank.num_rays() == 0) {
    throw Error("frame " + std::to_string(frame.index) + (frame.source.empty() ? "" : " ('" + frame.source + "')") +
                " has no valid depth in (" + std::to_string(sampling.min_depth_m) + ", " +
                std::to_string(sampling.max_depth_m) + "] m to track");
  }
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  const SdfSamples s = sample_sdf_rays(bank, torch::zeros({1}, torch::kInt64), sampling, gen);
  return {s.points, s.bound, s.kind};
}

TrackingResult track_frame(const WorldSdf& sdf, const FrameSamples& samples, const Eigen::Matrix4d& T_hat,
                           const TrackingConfig& c) {
  TrackingResult out;
  const auto T_hat_t = to_tensor(T_hat, torch::kFloat64).unsqueeze(0);
  auto eps = torch::zeros({1, 6}, torch::dtype(torch::kFloat64).requires_grad(true));
  torch::optim::Adam opt({eps}, torch::optim::AdamOptions(c.learning_rate));
  const auto& p = samples.points_sensor;
  auto sdf_cost = [&](const torch::Tensor& T) {
    const auto R = T.select(0, 0).slice(0, 0, 3).slice(1, 0, 3).to(torch::kFloat32);
    const auto t = T.select(0, 0).slice(0, 0, 3).select(1, 3).to(torch::kFloat32);
    return sdf_loss(sdf(torch::addmm(t, p, R.t())), samples.bound, c.loss).total;
  };
  for (int it = 0; it < c.iterations; ++it) {
    set_decayed_adam_step(opt, c.learning_rate, c.final_lr_factor, it, c.iterations);
    opt.zero_grad();
    const auto cost = sdf_cost(corrected_pose(T_hat_t, eps));
    if (it == 0) out.initial_cost = cost.item<double>();
    (cost.to(torch::kFloat64) + trust_region_cost(eps, c.trust_region)).backward();
    const auto before = eps.detach().clone();
    opt.step();
    out.iterations = it + 1;
    const double step =
        pose_deviation(eps.detach() - before, c.trust_region.rotation_length_m).item<double>();
    if (!std::isfinite(step)) throw Error("tracking diverged (non-finite pose update)");
    if (it + 1 >= c.min_iterations && step < c.convergence_m) {
      out.converged = true;
      break;
    }
  }
  torch::NoGradGuard no_grad;
  const auto T = corrected_pose(T_hat_t, eps.detach());
  out.final_cost = c.iterations > 0 ? sdf_cost(T).item<double>() : 0.0;
  if (c.iterations == 0) out.initial_cost = out.final_cost = sdf_cost(T).item<double>();
  out.T_world_sensor = to_eigen_matrix4(T.select(0, 0));
  const auto e = eps.detach();
  for (int i = 0; i < 6; ++i) out.eps[i] = e[0][i].item<double>();
  return out;
}

}  // namespace higs
