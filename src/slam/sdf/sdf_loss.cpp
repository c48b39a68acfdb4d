#include "slam/sdf/sdf_loss.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {

SdfLossConfig SdfLossConfig::from_json(const Json& j, const std::string& path) {
  SdfLossConfig c;
  ConfigReader r(j, path);
  r.get("truncation_m", c.truncation_m);
  r.get("surface_weight", c.surface_weight);
  r.get("free_space_weight", c.free_space_weight);
  r.get("beta", c.beta);
  r.get("lower_bound_m", c.lower_bound_m);
  r.get("max_exponent", c.max_exponent);
  r.finish();
  c.validate(path);
  return c;
}

Json SdfLossConfig::to_json() const {
  return {{"truncation_m", truncation_m},   {"surface_weight", surface_weight},
          {"free_space_weight", free_space_weight}, {"beta", beta},
          {"lower_bound_m", lower_bound_m}, {"max_exponent", max_exponent}};
}

void SdfLossConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(std::isfinite(truncation_m) && truncation_m > 0, p + "truncation_m",
                 "must be > 0", truncation_m);
  config_require(std::isfinite(surface_weight) && surface_weight >= 0, p + "surface_weight",
                 "must be >= 0", surface_weight);
  config_require(std::isfinite(free_space_weight) && free_space_weight >= 0,
                 p + "free_space_weight", "must be >= 0", free_space_weight);
  config_require(std::isfinite(beta) && beta > 0, p + "beta", "must be > 0", beta);
  config_require(std::isfinite(lower_bound_m), p + "lower_bound_m", "must be finite",
                 lower_bound_m);
  config_require(std::isfinite(max_exponent) && max_exponent > 0, p + "max_exponent",
                 "must be > 0", max_exponent);
}

SdfLossTerms sdf_loss(const torch::Tensor& pred, const torch::Tensor& bound,
                      const SdfLossConfig& c) {
  check_tensor(pred, "pred", {-1});
  check_tensor(bound, "bound", {pred.size(0)});
  const auto b = bound.to(pred.dtype());
  const double m = std::max<int64_t>(pred.size(0), 1);
  const auto near = b < c.truncation_m;
  // Eq. 4: direct supervision near the surface.
  const auto c_sdf = c.surface_weight * (pred - b).abs();
  // Eq. 5-7: bounds in free space.
  const auto c_lo = (torch::clamp_max(c.beta * (c.lower_bound_m - pred), c.max_exponent).exp() - 1.0)
                        .clamp_min(0.0);
  const auto c_up = (pred - b).clamp_min(0.0);
  const auto c_bnd = c.free_space_weight * torch::maximum(c_lo, c_up);
  SdfLossTerms out;
  out.near_surface = torch::where(near, c_sdf, torch::zeros_like(c_sdf)).sum() / m;
  out.free_space = torch::where(near, torch::zeros_like(c_bnd), c_bnd).sum() / m;
  out.total = out.near_surface + out.free_space;
  return out;
}

}  // namespace higs
