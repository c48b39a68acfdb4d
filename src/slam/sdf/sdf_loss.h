// SDF mapping cost of Sec. 4.1 of the paper (Eq. 4-7, after iSDF; data flow in
// docs/ARCHITECTURE.md) for predictions h at samples with ray bounds b (sdf_sampling.h):
//   near surface (b < truncation_m):  c_sdf = surface_weight * |h - b|            (Eq. 4)
//   free space   (b >= truncation_m): c_lo  = max(exp(beta (b_lo - h)) - 1, 0)    (Eq. 5)
//                                      c_up  = max(h - b_up, 0)                    (Eq. 6)
//                                      c_bnd = free_space_weight * max(c_lo, c_up) (Eq. 7)
// with b_lo = lower_bound_m (0: the sample is in observed free space) and
// b_up = b. Samples behind the surface (b < 0) count as near surface, as in
// iSDF, so every sample our sampler produces with |b| < truncation is
// supervised directly. The cost is the mean over all samples; no Eikonal
// term (the paper drops it for speed).
#pragma once
#include <torch/types.h>

#include "core/base/config.h"

namespace higs {

struct SdfLossConfig {
  double truncation_m = 0.3;     // iSDF: 0.29 (trunc_distance)
  double surface_weight = 5.4;   // w_sdf; iSDF: 5.38 (trunc_weight)
  double free_space_weight = 1.0;
  double beta = 5.0;             // exponential lower-bound sharpness
  double lower_bound_m = 0.0;    // b_lo
  // exp() argument cap: keeps a diverged prediction from overflowing to inf
  // (exp(20) ~ 5e8, far beyond any sane cost).
  double max_exponent = 20.0;

  static SdfLossConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// Scalar tensors; near_surface + free_space = total (each already divided by M).
struct SdfLossTerms {
  torch::Tensor total;
  torch::Tensor near_surface;
  torch::Tensor free_space;
};

// pred: [M] float SDF predictions (differentiable), bound: [M] ray bounds.
SdfLossTerms sdf_loss(const torch::Tensor& pred, const torch::Tensor& bound,
                      const SdfLossConfig& config);

}  // namespace higs
