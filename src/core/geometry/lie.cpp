#include "core/geometry/lie.h"

#include <initializer_list>

#include "core/base/tensor_check.h"

namespace higs {
namespace {

// Below theta^2 = kSmallTheta2 (theta < 0.1) the coefficient functions are
// evaluated from their Taylor series in theta^2. Five terms leave a truncation
// error below 1e-18 there, so the switch is invisible in float64, while the
// closed forms above it lose at most ~1e-4 relative to cancellation in float32
// on terms that are themselves O(theta^2) small.
constexpr double kSmallTheta2 = 1e-2;

// Near the identity so3_log reads the angle from |skew part| = sin(theta);
// below this sin^2 the arcsin series is used (its truncation is ~1e-20).
constexpr double kSmallSin2 = 1e-6;

// cos(theta) below this (theta > ~2.69 rad) selects the symmetric-part
// branch of so3_log, where sin(theta) is too small to carry the axis.
constexpr double kNearPiCos = -0.9;

torch::Tensor horner(const torch::Tensor& x, std::initializer_list<double> coeffs) {
  // coeffs are c0, c1, ... of c0 + c1 x + c2 x^2 + ...
  const double* c = coeffs.end();
  torch::Tensor acc = torch::full_like(x, *(--c));
  while (c != coeffs.begin()) acc = acc * x + *(--c);
  return acc;
}

// Coefficients of exp and the left Jacobian as functions of theta^2 [B]:
//   R   = I + A K + B K^2,  A = sin(t)/t, B = (1 - cos t)/t^2
//   J_l = I + B K + C K^2,  C = (t - sin t)/t^3
// (Barfoot 2017, eqs. 7.14 and 7.86).
struct So3Coeffs {
  torch::Tensor A, B, C;
};

So3Coeffs so3_coeffs(const torch::Tensor& theta2) {
  const torch::Tensor small = theta2 < kSmallTheta2;
  // Safe input for the closed forms: masked entries never see theta = 0, so
  // their (discarded) gradients stay finite.
  const torch::Tensor t2 = torch::where(small, torch::ones_like(theta2), theta2);
  const torch::Tensor t = torch::sqrt(t2);
  const torch::Tensor s = torch::sin(t);
  const torch::Tensor half_s = torch::sin(0.5 * t);
  So3Coeffs k;
  // B via 2 sin^2(t/2) avoids the cancellation of 1 - cos t.
  k.A = torch::where(small, horner(theta2, {1.0, -1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880}),
                     s / t);
  k.B = torch::where(small,
                     horner(theta2, {0.5, -1.0 / 24, 1.0 / 720, -1.0 / 40320, 1.0 / 3628800}),
                     2.0 * half_s * half_s / t2);
  k.C = torch::where(
      small, horner(theta2, {1.0 / 6, -1.0 / 120, 1.0 / 5040, -1.0 / 362880, 1.0 / 39916800}),
      (t - s) / (t2 * t));
  return k;
}

void check_vec(const torch::Tensor& x, const char* name, int64_t n) {
  check_tensor(x, name, {-1, n});
  TORCH_CHECK(x.is_floating_point(), name, ": expected a floating-point tensor, got ",
              x.scalar_type());
}

void check_mat(const torch::Tensor& x, const char* name, int64_t n, bool allow_single) {
  TORCH_CHECK(x.defined(), name, ": tensor is undefined");
  const bool batched = x.dim() == 3 && x.size(1) == n && x.size(2) == n;
  const bool single = allow_single && x.dim() == 2 && x.size(0) == n && x.size(1) == n;
  TORCH_CHECK(batched || single, name, ": expected shape ", allow_single ? "[4,4] or " : "",
              "[B,", n, ",", n, "], got ", shape_string(x));
  TORCH_CHECK(x.is_floating_point(), name, ": expected a floating-point tensor, got ",
              x.scalar_type());
}

// Identity [B,3,3] with the options of `like`.
torch::Tensor eye_batch(int64_t b, const torch::Tensor& like) {
  return torch::eye(3, like.options()).expand({b, 3, 3});
}

// R [...,3,3], t [...,3] -> [...,4,4].
torch::Tensor make_se3(const torch::Tensor& R, const torch::Tensor& t) {
  const torch::Tensor top = torch::cat({R, t.unsqueeze(-1)}, -1);
  std::vector<int64_t> shape(top.sizes().begin(), top.sizes().end());
  shape[shape.size() - 2] = 1;
  const torch::Tensor bottom =
      torch::tensor({0.0, 0.0, 0.0, 1.0}, R.options()).expand(shape);
  return torch::cat({top, bottom}, -2);
}

torch::Tensor rotation_part(const torch::Tensor& T) { return T.narrow(-2, 0, 3).narrow(-1, 0, 3); }
torch::Tensor translation_part(const torch::Tensor& T) { return T.narrow(-2, 0, 3).select(-1, 3); }

}  // namespace

torch::Tensor so3_hat(const torch::Tensor& omega) {
  check_vec(omega, "omega", 3);
  const torch::Tensor x = omega.select(1, 0), y = omega.select(1, 1), z = omega.select(1, 2);
  const torch::Tensor o = torch::zeros_like(x);
  return torch::stack({o, -z, y, z, o, -x, -y, x, o}, 1).view({-1, 3, 3});
}

torch::Tensor so3_vee(const torch::Tensor& K) {
  check_mat(K, "K", 3, false);
  // Antisymmetrise first so that vee(R) of a rotation gives its skew part.
  return 0.5 * torch::stack({K.select(1, 2).select(1, 1) - K.select(1, 1).select(1, 2),
                             K.select(1, 0).select(1, 2) - K.select(1, 2).select(1, 0),
                             K.select(1, 1).select(1, 0) - K.select(1, 0).select(1, 1)},
                            1);
}

torch::Tensor so3_exp(const torch::Tensor& omega) {
  const torch::Tensor K = so3_hat(omega);
  const So3Coeffs k = so3_coeffs((omega * omega).sum(1));
  const torch::Tensor KK = torch::matmul(K, K);
  // Rodrigues' formula (Barfoot 2017, eq. 7.14).
  return eye_batch(omega.size(0), omega) + k.A.view({-1, 1, 1}) * K + k.B.view({-1, 1, 1}) * KK;
}

torch::Tensor so3_log(const torch::Tensor& R) {
  check_mat(R, "R", 3, false);
  const int64_t b = R.size(0);
  const torch::Tensor v = so3_vee(R);  // sin(theta) * axis
  const torch::Tensor n2 = (v * v).sum(1);
  const torch::Tensor tr = R.diagonal(0, 1, 2).sum(1);
  const torch::Tensor c = torch::clamp(0.5 * (tr - 1.0), -1.0, 1.0);  // cos(theta)

  const torch::Tensor small = (n2 < kSmallSin2) & (c > 0);
  const torch::Tensor near_pi = c < kNearPiCos;
  const torch::Tensor general = ~(small | near_pi);

  // Near the identity: theta / sin(theta) = arcsin(s)/s as a series in s^2.
  const torch::Tensor w_small = v * horner(n2, {1.0, 1.0 / 6, 3.0 / 40, 5.0 / 112}).unsqueeze(1);

  // General case: theta = atan2(sin, cos) is accurate over the whole range.
  const torch::Tensor n = torch::sqrt(torch::where(general, n2, torch::ones_like(n2)));
  const torch::Tensor w_gen = v * (torch::atan2(n, c) / n).unsqueeze(1);

  // Near pi: (R + R^T)/2 = cos(t) I + (1 - cos t) a a^T, so the column of
  // a a^T with the largest diagonal gives the axis up to sign; the sign comes
  // from the skew part, which is sin(t) a with sin(t) > 0.
  const torch::Tensor c_pi = torch::where(near_pi, c, -torch::ones_like(c));
  const torch::Tensor theta_pi =
      torch::atan2(torch::sqrt(torch::clamp_min(n2, 1e-30)), c_pi).unsqueeze(1);
  const torch::Tensor S = 0.5 * (R + R.transpose(1, 2));
  const torch::Tensor M =
      (S - c_pi.view({-1, 1, 1}) * eye_batch(b, R)) / (1.0 - c_pi).view({-1, 1, 1});
  const torch::Tensor diag = M.diagonal(0, 1, 2);
  // Entries of diag sum to 1 for a rotation, so the largest is >= 1/3.
  const torch::Tensor k = std::get<1>(diag.max(1, /*keepdim=*/true));  // [B,1]
  const torch::Tensor row = M.gather(1, k.unsqueeze(2).expand({b, 1, 3})).squeeze(1);
  const torch::Tensor axis = row / torch::sqrt(torch::clamp_min(diag.gather(1, k), 1e-30));
  const torch::Tensor sign = torch::where((axis * v).sum(1, true) < 0,
                                          -torch::ones_like(theta_pi), torch::ones_like(theta_pi));
  const torch::Tensor w_pi = axis * theta_pi * sign;

  return torch::where(small.unsqueeze(1), w_small,
                      torch::where(near_pi.unsqueeze(1), w_pi, w_gen));
}

torch::Tensor so3_left_jacobian(const torch::Tensor& omega) {
  const torch::Tensor K = so3_hat(omega);
  const So3Coeffs k = so3_coeffs((omega * omega).sum(1));
  return eye_batch(omega.size(0), omega) + k.B.view({-1, 1, 1}) * K +
         k.C.view({-1, 1, 1}) * torch::matmul(K, K);
}

torch::Tensor so3_left_jacobian_inv(const torch::Tensor& omega) {
  const torch::Tensor K = so3_hat(omega);
  const torch::Tensor theta2 = (omega * omega).sum(1);
  const torch::Tensor small = theta2 < kSmallTheta2;
  const torch::Tensor t2 = torch::where(small, torch::ones_like(theta2), theta2);
  const torch::Tensor t = torch::sqrt(t2);
  // J_l^-1 = I - K/2 + D K^2 with D = 1/t^2 - cot(t/2)/(2t) (Barfoot 2017,
  // eq. 7.87 rewritten); the cot form stays finite at t = pi where sin t = 0.
  const torch::Tensor D_closed = 1.0 / t2 - torch::cos(0.5 * t) / (2.0 * t * torch::sin(0.5 * t));
  const torch::Tensor D = torch::where(
      small, horner(theta2, {1.0 / 12, 1.0 / 720, 1.0 / 30240, 1.0 / 1209600, 1.0 / 47900160}),
      D_closed);
  return eye_batch(omega.size(0), omega) - 0.5 * K + D.view({-1, 1, 1}) * torch::matmul(K, K);
}

torch::Tensor se3_exp(const torch::Tensor& xi) {
  check_vec(xi, "xi", 6);
  const torch::Tensor omega = xi.narrow(1, 0, 3);
  const torch::Tensor v = xi.narrow(1, 3, 3);
  const torch::Tensor K = so3_hat(omega);
  const torch::Tensor KK = torch::matmul(K, K);
  const So3Coeffs k = so3_coeffs((omega * omega).sum(1));
  const torch::Tensor I = eye_batch(xi.size(0), xi);
  const torch::Tensor R = I + k.A.view({-1, 1, 1}) * K + k.B.view({-1, 1, 1}) * KK;
  const torch::Tensor V = I + k.B.view({-1, 1, 1}) * K + k.C.view({-1, 1, 1}) * KK;
  return make_se3(R, torch::matmul(V, v.unsqueeze(2)).squeeze(2));
}

torch::Tensor se3_log(const torch::Tensor& T) {
  check_mat(T, "T", 4, false);
  const torch::Tensor omega = so3_log(rotation_part(T));
  const torch::Tensor v =
      torch::matmul(so3_left_jacobian_inv(omega), translation_part(T).unsqueeze(2)).squeeze(2);
  return torch::cat({omega, v}, 1);
}

torch::Tensor se3_compose(const torch::Tensor& A, const torch::Tensor& B) {
  check_mat(A, "A", 4, true);
  check_mat(B, "B", 4, true);
  return torch::matmul(A, B);
}

torch::Tensor se3_inverse(const torch::Tensor& T) {
  check_mat(T, "T", 4, true);
  const torch::Tensor Rt = rotation_part(T).transpose(-1, -2);
  const torch::Tensor t = -torch::matmul(Rt, translation_part(T).unsqueeze(-1)).squeeze(-1);
  return make_se3(Rt, t);
}

torch::Tensor transform_points(const torch::Tensor& T_dst_src, const torch::Tensor& points) {
  check_mat(T_dst_src, "T_dst_src", 4, true);
  TORCH_CHECK(points.defined() && (points.dim() == 2 || points.dim() == 3) && points.size(-1) == 3,
              "points: expected shape [N,3] or [B,N,3], got ", shape_string(points));
  TORCH_CHECK(T_dst_src.dim() == 3 || points.dim() == 2,
              "transform_points: [B,N,3] points need [B,4,4] transforms, got ",
              shape_string(T_dst_src));
  TORCH_CHECK(points.scalar_type() == T_dst_src.scalar_type(),
              "transform_points: dtype mismatch, T ", T_dst_src.scalar_type(), " vs points ",
              points.scalar_type());
  // p_dst = R p_src + t, as row vectors: P R^T + t.
  const torch::Tensor R = rotation_part(T_dst_src);
  const torch::Tensor t = translation_part(T_dst_src);
  return torch::matmul(points, R.transpose(-1, -2)) + t.unsqueeze(-2);
}

}  // namespace higs
