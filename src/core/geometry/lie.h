// Batched, differentiable SO(3) / SE(3) maps in LibTorch (docs/ARCHITECTURE.md:
// poses are corrected as T = T_hat * Exp(eps), eps = (omega, v) in R^6,
// rotation first). Every function works for float32 and float64 on any
// device, and autograd flows through all of them; branches are selected with
// torch::where on "safe" inputs so that gradients stay finite at exactly zero
// rotation. Formulas: Barfoot, "State Estimation for Robotics" (2017),
// Sec. 7.1; Sola et al., "A micro Lie theory for state estimation in
// robotics" (arXiv:1812.01537), App. A-B.
#pragma once
#include <torch/types.h>

namespace higs {

// omega: [B,3] -> skew-symmetric [B,3,3] with hat(a) b = a x b.
torch::Tensor so3_hat(const torch::Tensor& omega);

// K: [B,3,3] -> [B,3], the inverse of so3_hat (reads the skew part only).
torch::Tensor so3_vee(const torch::Tensor& K);

// omega: [B,3] rotation vector (axis * angle, radians) -> R: [B,3,3].
torch::Tensor so3_exp(const torch::Tensor& omega);

// R: [B,3,3] rotation matrices -> omega: [B,3] with |omega| in [0, pi].
// Exact near the identity (Taylor branch) and near pi (axis from the
// symmetric part, sign from the skew part).
torch::Tensor so3_log(const torch::Tensor& R);

// Left Jacobian of SO(3), J_l(omega): [B,3] -> [B,3,3]; this is also the
// "V" matrix of se3_exp (t = J_l(omega) v).
torch::Tensor so3_left_jacobian(const torch::Tensor& omega);

// Inverse left Jacobian J_l(omega)^-1: [B,3] -> [B,3,3].
torch::Tensor so3_left_jacobian_inv(const torch::Tensor& omega);

// xi: [B,6] = (omega, v) -> T: [B,4,4] = [exp(omega), J_l(omega) v; 0 0 0 1].
torch::Tensor se3_exp(const torch::Tensor& xi);

// T: [B,4,4] rigid transforms -> xi: [B,6] = (omega, v), the inverse of se3_exp.
torch::Tensor se3_log(const torch::Tensor& T);

// A, B: [4,4] or [B,4,4] (broadcast) -> A * B.
torch::Tensor se3_compose(const torch::Tensor& A, const torch::Tensor& B);

// T: [4,4] or [B,4,4] rigid -> T^-1 (uses R^T, not a general inverse).
torch::Tensor se3_inverse(const torch::Tensor& T);

// T_dst_src: [4,4] with points [N,3], or [B,4,4] with points [B,N,3] (or
// [N,3], shared by all B) -> points in the dst frame, same shape rules as
// matmul broadcasting: [N,3] or [B,N,3].
torch::Tensor transform_points(const torch::Tensor& T_dst_src, const torch::Tensor& points);

}  // namespace higs
