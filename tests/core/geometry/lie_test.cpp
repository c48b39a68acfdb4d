// SO(3)/SE(3) maps: round trips (near 0 and near pi), agreement with Eigen
// and with the matrix exponential, finite-difference gradient checks in
// double precision, and the Eigen bridge.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>

#include "core/geometry/eigen_bridge.h"
#include "core/geometry/lie.h"

namespace higs {
namespace {

const auto kF64 = torch::TensorOptions().dtype(torch::kFloat64);

// Unit axes (seeded) times the given angles: [B,3] float64.
torch::Tensor rotation_vectors(const std::vector<double>& angles, uint64_t seed) {
  torch::manual_seed(seed);
  torch::Tensor axes = torch::randn({static_cast<int64_t>(angles.size()), 3}, kF64);
  axes = axes / axes.norm(2, 1, true);
  return axes * torch::tensor(angles, kF64).unsqueeze(1);
}

const std::vector<double> kAngles = {0.0, 1e-8, 1e-5, 1e-3, 0.05, 0.0999, 0.1, 0.1001, 0.5, 1.0,
                                     2.0, 2.69, 2.7, 3.0, M_PI - 1e-3, M_PI - 1e-6};

double max_abs(const torch::Tensor& t) { return t.abs().max().item<double>(); }

// Full Jacobian by autograd vs central differences, in float64.
void expect_gradients_match(const std::function<torch::Tensor(const torch::Tensor&)>& f,
                            const torch::Tensor& x0, double tol) {
  torch::Tensor x = x0.clone().set_requires_grad(true);
  const torch::Tensor y = f(x).reshape({-1});
  const int64_t m = y.numel(), n = x.numel();
  torch::Tensor J_auto = torch::zeros({m, n}, kF64);
  for (int64_t i = 0; i < m; ++i) {
    const auto g = torch::autograd::grad({y[i]}, {x}, {}, /*retain_graph=*/true,
                                         /*create_graph=*/false, /*allow_unused=*/true)[0];
    if (g.defined()) J_auto[i] = g.reshape({-1});
  }
  ASSERT_TRUE(torch::isfinite(J_auto).all().item<bool>()) << "non-finite autograd gradient";
  const double h = 1e-6;
  torch::Tensor J_num = torch::zeros({m, n}, kF64);
  torch::NoGradGuard no_grad;
  for (int64_t j = 0; j < n; ++j) {
    torch::Tensor xp = x0.clone(), xm = x0.clone();
    xp.view({-1})[j] += h;
    xm.view({-1})[j] -= h;
    J_num.select(1, j).copy_((f(xp) - f(xm)).reshape({-1}) / (2 * h));
  }
  EXPECT_LT(max_abs(J_auto - J_num), tol) << "autograd:\n" << J_auto << "\nnumeric:\n" << J_num;
}

TEST(So3, HatVeeAndCrossProduct) {
  const torch::Tensor a = torch::tensor({{1.0, -2.0, 0.5}}, kF64);
  const torch::Tensor b = torch::tensor({{0.3, 0.7, -1.1}}, kF64);
  const torch::Tensor axb = torch::matmul(so3_hat(a), b.unsqueeze(2)).squeeze(2);
  EXPECT_LT(max_abs(axb - torch::cross(a, b, 1)), 1e-15);
  EXPECT_LT(max_abs(so3_vee(so3_hat(a)) - a), 1e-15);
}

TEST(So3, ExpMatchesEigenAngleAxis) {
  const torch::Tensor w = rotation_vectors(kAngles, 1);
  const torch::Tensor R = so3_exp(w);
  for (int64_t i = 0; i < w.size(0); ++i) {
    const Eigen::Vector3d wi(w[i][0].item<double>(), w[i][1].item<double>(), w[i][2].item<double>());
    const double angle = wi.norm();
    const Eigen::Matrix3d ref =
        angle > 0 ? Eigen::AngleAxisd(angle, wi / angle).toRotationMatrix()
                  : Eigen::Matrix3d::Identity();
    EXPECT_LT((to_eigen_matrix3(R[i]) - ref).cwiseAbs().maxCoeff(), 1e-14) << "angle " << angle;
  }
}

TEST(So3, LogInvertsExpNearZeroAndNearPi) {
  const torch::Tensor w = rotation_vectors(kAngles, 2);
  const torch::Tensor w2 = so3_log(so3_exp(w));
  for (int64_t i = 0; i < w.size(0); ++i) {
    const double err = max_abs(w2[i] - w[i]);
    EXPECT_LT(err, 1e-12) << "angle " << kAngles[i];
    // Relative accuracy matters for the tiny angles.
    if (kAngles[i] > 0) {
      EXPECT_LT(err / kAngles[i], 1e-7) << "angle " << kAngles[i];
    }
  }
}

TEST(So3, LogOfHalfTurnsHasAnglePi) {
  // Exactly pi: the axis is defined up to sign; exp(log(R)) must give R back.
  const torch::Tensor R = torch::stack({torch::diag(torch::tensor({1.0, -1.0, -1.0}, kF64)),
                                        torch::diag(torch::tensor({-1.0, -1.0, 1.0}, kF64)),
                                        so3_exp(rotation_vectors({M_PI}, 3))[0]});
  const torch::Tensor w = so3_log(R);
  EXPECT_LT(max_abs(w.norm(2, 1) - M_PI), 1e-12);
  EXPECT_LT(max_abs(so3_exp(w) - R), 1e-12);
}

TEST(So3, Float32RoundTrip) {
  const std::vector<double> angles = {0.0, 1e-6, 0.05, 0.1, 1.0, 2.8, M_PI - 1e-3};
  const torch::Tensor w = rotation_vectors(angles, 4).to(torch::kFloat32);
  const torch::Tensor R = so3_exp(w);
  EXPECT_EQ(R.scalar_type(), torch::kFloat32);
  EXPECT_LT(max_abs(so3_log(R) - w), 2e-5);
  const torch::Tensor RtR = torch::matmul(R.transpose(1, 2), R);
  EXPECT_LT(max_abs(RtR - torch::eye(3)), 1e-6);
}

TEST(So3, LeftJacobianInverse) {
  const torch::Tensor w = rotation_vectors(kAngles, 5);
  const torch::Tensor I = torch::matmul(so3_left_jacobian(w), so3_left_jacobian_inv(w));
  EXPECT_LT(max_abs(I - torch::eye(3, kF64)), 1e-9);
}

TEST(Se3, ExpMatchesMatrixExponential) {
  const torch::Tensor w = rotation_vectors(kAngles, 6);
  torch::manual_seed(7);
  const torch::Tensor xi = torch::cat({w, torch::randn({w.size(0), 3}, kF64)}, 1);
  // The twist matrix [hat(omega) v; 0 0] exponentiated by a general method.
  torch::Tensor X = torch::zeros({w.size(0), 4, 4}, kF64);
  X.narrow(1, 0, 3).narrow(2, 0, 3).copy_(so3_hat(w));
  X.narrow(1, 0, 3).select(2, 3).copy_(xi.narrow(1, 3, 3));
  EXPECT_LT(max_abs(se3_exp(xi) - torch::matrix_exp(X)), 1e-12);
}

TEST(Se3, LogInvertsExp) {
  const torch::Tensor w = rotation_vectors(kAngles, 8);
  torch::manual_seed(9);
  const torch::Tensor xi = torch::cat({w, 2.0 * torch::randn({w.size(0), 3}, kF64)}, 1);
  const torch::Tensor T = se3_exp(xi);
  EXPECT_LT(max_abs(se3_log(T) - xi), 1e-9);
  EXPECT_LT(max_abs(se3_exp(se3_log(T)) - T), 1e-12);
}

TEST(Se3, ComposeInverseAndTransformPoints) {
  torch::manual_seed(10);
  const torch::Tensor A = se3_exp(torch::randn({4, 6}, kF64));
  const torch::Tensor B = se3_exp(torch::randn({4, 6}, kF64));
  const torch::Tensor I = torch::eye(4, kF64).expand({4, 4, 4});
  EXPECT_LT(max_abs(se3_compose(A, se3_inverse(A)) - I), 1e-12);
  EXPECT_LT(max_abs(se3_inverse(se3_compose(A, B)) -
                    se3_compose(se3_inverse(B), se3_inverse(A))),
            1e-12);
  // transform_points agrees with Eigen for a single pose, and batched.
  const torch::Tensor P = torch::randn({5, 3}, kF64);
  const Eigen::Matrix4d A0 = to_eigen_matrix4(A[0]);
  const Eigen::Matrix3Xd ref =
      (A0.topLeftCorner<3, 3>() * to_eigen_points(P)).colwise() + A0.topRightCorner<3, 1>();
  EXPECT_LT((to_eigen_points(transform_points(A[0], P)) - ref).cwiseAbs().maxCoeff(), 1e-12);
  const torch::Tensor shared = transform_points(A, P);
  const torch::Tensor batched = transform_points(A, P.expand({4, 5, 3}));
  ASSERT_EQ(shared.sizes(), (std::vector<int64_t>{4, 5, 3}));
  EXPECT_LT(max_abs(shared - batched), 1e-15);
  EXPECT_LT(max_abs(shared[0] - transform_points(A[0], P)), 1e-15);
  EXPECT_THROW(transform_points(A[0], P.expand({4, 5, 3})), c10::Error);
  EXPECT_THROW(so3_exp(torch::zeros({3}, kF64)), c10::Error);
}

TEST(LieGradients, So3ExpMatchesFiniteDifferences) {
  // Includes exactly zero, both sides of the Taylor switch, and near pi.
  const torch::Tensor w = rotation_vectors({0.0, 1e-4, 0.05, 0.1, 0.3, 1.5, 3.0}, 11);
  expect_gradients_match([](const torch::Tensor& x) { return so3_exp(x); }, w, 1e-8);
}

TEST(LieGradients, Se3ExpMatchesFiniteDifferences) {
  const torch::Tensor w = rotation_vectors({0.0, 1e-4, 0.05, 0.1, 0.3, 1.5, 3.0}, 12);
  torch::manual_seed(13);
  const torch::Tensor xi = torch::cat({w, torch::randn({w.size(0), 3}, kF64)}, 1);
  expect_gradients_match([](const torch::Tensor& x) { return se3_exp(x); }, xi, 1e-8);
}

TEST(LieGradients, LogsMatchFiniteDifferences) {
  const torch::Tensor w = rotation_vectors({0.0, 1e-4, 0.3, 1.5, 2.8}, 14);
  torch::manual_seed(15);
  const torch::Tensor xi = torch::cat({w, torch::randn({w.size(0), 3}, kF64)}, 1);
  expect_gradients_match([](const torch::Tensor& R) { return so3_log(R); }, so3_exp(w), 1e-7);
  expect_gradients_match([](const torch::Tensor& T) { return se3_log(T); }, se3_exp(xi), 1e-7);
}

TEST(LieGradients, FiniteAtZeroRotation) {
  torch::Tensor xi = torch::zeros({2, 6}, kF64).set_requires_grad(true);
  const torch::Tensor loss = se3_log(se3_exp(xi)).pow(2).sum() + se3_exp(xi).sum();
  loss.backward();
  EXPECT_TRUE(torch::isfinite(xi.grad()).all().item<bool>());
}

TEST(EigenBridge, RoundTripsAndRigidity) {
  torch::manual_seed(16);
  const torch::Tensor T = se3_exp(torch::randn({3, 6}, kF64));
  const std::vector<Eigen::Matrix4d> Ts = to_eigen_matrix4_batch(T);
  ASSERT_EQ(Ts.size(), 3u);
  EXPECT_DOUBLE_EQ(Ts[1](0, 3), T[1][0][3].item<double>());
  EXPECT_DOUBLE_EQ(Ts[2](2, 1), T[2][2][1].item<double>());
  EXPECT_TRUE(torch::equal(to_tensor(Ts), T));
  EXPECT_TRUE(torch::equal(to_tensor(Ts[0]), T[0]));
  EXPECT_TRUE(torch::equal(to_tensor(to_eigen_matrix3(T[0].narrow(0, 0, 3).narrow(1, 0, 3))),
                           T[0].narrow(0, 0, 3).narrow(1, 0, 3)));
  EXPECT_EQ(to_tensor(Ts, torch::kFloat32).scalar_type(), torch::kFloat32);
  const torch::Tensor P = torch::randn({7, 3});
  const Eigen::Matrix3Xd Pe = to_eigen_points(P);
  EXPECT_EQ(Pe.cols(), 7);
  EXPECT_FLOAT_EQ(static_cast<float>(Pe(1, 4)), P[4][1].item<float>());
  EXPECT_TRUE(torch::equal(points_to_tensor(Pe), P));

  EXPECT_TRUE(is_rigid(Ts[0], 1e-9));
  Eigen::Matrix4d bad = Ts[0];
  bad.topLeftCorner<3, 3>() *= 1.01;
  EXPECT_FALSE(is_rigid(bad));
  bad = Ts[0];
  bad.row(0) *= -1.0;  // a reflection: orthonormal, det -1
  EXPECT_FALSE(is_rigid(bad));
  bad = Ts[0];
  bad(3, 0) = 0.5;
  EXPECT_FALSE(is_rigid(bad));
  bad = Ts[0];
  bad(1, 3) = std::nan("");
  EXPECT_FALSE(is_rigid(bad));
}

TEST(LieDevice, CudaMatchesCpu) {
  if (!torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device";
  const torch::Tensor xi = torch::cat({rotation_vectors(kAngles, 17), torch::ones({16, 3}, kF64)}, 1);
  const torch::Tensor T_gpu = se3_exp(xi.to(torch::kCUDA).to(torch::kFloat32));
  EXPECT_LT(max_abs(T_gpu.cpu().to(torch::kFloat64) - se3_exp(xi)), 1e-5);
  EXPECT_LT(max_abs(se3_log(T_gpu).cpu().to(torch::kFloat64) - xi), 1e-3);
}

}  // namespace
}  // namespace higs
