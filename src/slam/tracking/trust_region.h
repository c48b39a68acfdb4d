// Pose corrections and the trust-region term of local SLAM (Sec. 3.4.1 of the
// paper, Eq. trust_region): a pose is T = T_hat * Exp(eps) with eps = (omega,
// v) in R^6 (rotation first, core/geometry/lie.h), and
//   rho(T_hat, T) = weight * max(||Log(T_hat^-1 T)||_W - radius_m, 0).
// Since T_hat^-1 T = Exp(eps) and Log(Exp(eps)) = eps for |omega| < pi, the
// term is evaluated on eps directly (exact, and differentiable at eps = 0).
//
// Weighting of ||.||_W: ||(L * omega, v)||_2 with L = rotation_length_m. A
// rotation of theta radians counts as the displacement it causes at L metres
// from the sensor (the arc L * theta); L = 1 m makes 3 deg about as costly as
// 5.2 cm, the scale of indoor RGB-D drift per second. The radius is then in
// metres of that combined displacement.
#pragma once
#include <torch/types.h>

#include "core/base/config.h"

namespace torch::optim {
class Adam;
}

namespace higs {

struct TrustRegionConfig {
  double weight = 10.0;           // w; 0 switches the term off
  double radius_m = 0.05;         // tau: free deviation from T_hat
  double rotation_length_m = 1.0; // L: metres per radian in ||.||_W

  static TrustRegionConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// eps: [B,6] -> [B], ||(L omega, v)||_2 (the pose deviation of T_hat Exp(eps) from T_hat).
torch::Tensor pose_deviation(const torch::Tensor& eps, double rotation_length_m);

// eps: [B,6] -> scalar, sum over B of rho (differentiable in eps).
torch::Tensor trust_region_cost(const torch::Tensor& eps, const TrustRegionConfig& config);

// T_hat: [B,4,4] (or [4,4]), eps: [B,6] -> T_hat * Exp(eps): [B,4,4].
torch::Tensor corrected_pose(const torch::Tensor& T_hat, const torch::Tensor& eps);

// Sets the step of iteration `it` of `iterations` on every group of `adam`:
// learning_rate decaying exponentially to learning_rate * final_factor at
// the last iteration. Adam's steps keep their size whatever the gradient, so
// a pose optimised with a constant step ends jittering by about the step.
void set_decayed_adam_step(torch::optim::Adam& adam, double learning_rate, double final_factor, int it,
                           int iterations);

}  // namespace higs
