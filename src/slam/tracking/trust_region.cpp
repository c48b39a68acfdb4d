#include "slam/tracking/trust_region.h"

#include <torch/optim/adam.h>

#include <algorithm>
#include <cmath>

#include "core/base/tensor_check.h"
#include "core/geometry/lie.h"

namespace higs {

TrustRegionConfig TrustRegionConfig::from_json(const Json& j, const std::string& path) {
  TrustRegionConfig c;
  ConfigReader r(j, path);
  r.get("weight", c.weight);
  r.get("radius_m", c.radius_m);
  r.get("rotation_length_m", c.rotation_length_m);
  r.finish();
  c.validate(path);
  return c;
}

Json TrustRegionConfig::to_json() const {
  return {{"weight", weight}, {"radius_m", radius_m}, {"rotation_length_m", rotation_length_m}};
}

void TrustRegionConfig::validate(const std::string& path) const {
  config_require(std::isfinite(weight) && weight >= 0, config_key_path(path, "weight"),
                 "must be >= 0", weight);
  config_require(std::isfinite(radius_m) && radius_m >= 0, config_key_path(path, "radius_m"),
                 "must be >= 0", radius_m);
  config_require(std::isfinite(rotation_length_m) && rotation_length_m > 0,
                 config_key_path(path, "rotation_length_m"), "must be > 0", rotation_length_m);
}

torch::Tensor pose_deviation(const torch::Tensor& eps, double rotation_length_m) {
  check_tensor(eps, "eps", {-1, 6});
  const auto w = torch::cat({eps.slice(1, 0, 3) * rotation_length_m, eps.slice(1, 3, 6)}, 1);
  // sqrt(x + tiny) instead of norm(): a finite gradient at eps = 0.
  return (w.square().sum(1) + 1e-18).sqrt();
}

torch::Tensor trust_region_cost(const torch::Tensor& eps, const TrustRegionConfig& c) {
  if (c.weight == 0) return torch::zeros({}, eps.options());
  return (pose_deviation(eps, c.rotation_length_m) - c.radius_m).clamp_min(0).sum() * c.weight;
}

torch::Tensor corrected_pose(const torch::Tensor& T_hat, const torch::Tensor& eps) {
  check_tensor(eps, "eps", {-1, 6});
  return se3_compose(T_hat.to(eps.dtype()), se3_exp(eps));
}

void set_decayed_adam_step(torch::optim::Adam& adam, double learning_rate, double final_factor, int it,
                           int iterations) {
  const double lr = learning_rate * std::pow(final_factor, double(it) / std::max(1, iterations - 1));
  for (auto& group : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

}  // namespace higs
