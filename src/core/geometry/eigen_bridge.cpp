#include "core/geometry/eigen_bridge.h"

#include <cmath>
#include <cstring>

#include "core/base/tensor_check.h"

namespace higs {
namespace {

using RowMajor4 = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// CPU, float64, contiguous copy (a no-op when the tensor already is one).
torch::Tensor as_cpu_double(const torch::Tensor& t, const char* name) {
  TORCH_CHECK(t.is_floating_point(), name, ": expected a floating-point tensor, got ",
              t.scalar_type());
  return t.detach().to(torch::kCPU, torch::kFloat64).contiguous();
}

}  // namespace

Eigen::Matrix4d to_eigen_matrix4(const torch::Tensor& T) {
  check_tensor(T, "T", {4, 4});
  const torch::Tensor c = as_cpu_double(T, "T");
  return Eigen::Map<const RowMajor4>(c.data_ptr<double>());
}

std::vector<Eigen::Matrix4d> to_eigen_matrix4_batch(const torch::Tensor& T) {
  check_tensor(T, "T", {-1, 4, 4});
  const torch::Tensor c = as_cpu_double(T, "T");
  const double* p = c.data_ptr<double>();
  std::vector<Eigen::Matrix4d> out(static_cast<size_t>(c.size(0)));
  for (size_t i = 0; i < out.size(); ++i) out[i] = Eigen::Map<const RowMajor4>(p + 16 * i);
  return out;
}

Eigen::Matrix3d to_eigen_matrix3(const torch::Tensor& R) {
  check_tensor(R, "R", {3, 3});
  const torch::Tensor c = as_cpu_double(R, "R");
  return Eigen::Map<const RowMajor3>(c.data_ptr<double>());
}

Eigen::Matrix3Xd to_eigen_points(const torch::Tensor& points) {
  check_tensor(points, "points", {-1, 3});
  const torch::Tensor c = as_cpu_double(points, "points");
  // [N,3] row-major is exactly the memory of a column-major 3xN matrix.
  return Eigen::Map<const Eigen::Matrix3Xd>(c.data_ptr<double>(), 3, c.size(0));
}

torch::Tensor to_tensor(const Eigen::Matrix4d& T, torch::ScalarType dtype) {
  const RowMajor4 r = T;
  return torch::from_blob(const_cast<double*>(r.data()), {4, 4}, torch::kFloat64)
      .to(dtype, /*non_blocking=*/false, /*copy=*/true);
}

torch::Tensor to_tensor(const std::vector<Eigen::Matrix4d>& Ts, torch::ScalarType dtype) {
  torch::Tensor out = torch::empty({static_cast<int64_t>(Ts.size()), 4, 4}, torch::kFloat64);
  double* p = out.data_ptr<double>();
  for (size_t i = 0; i < Ts.size(); ++i) Eigen::Map<RowMajor4>(p + 16 * i) = Ts[i];
  return out.to(dtype);
}

torch::Tensor to_tensor(const Eigen::Matrix3d& R, torch::ScalarType dtype) {
  const RowMajor3 r = R;
  return torch::from_blob(const_cast<double*>(r.data()), {3, 3}, torch::kFloat64)
      .to(dtype, /*non_blocking=*/false, /*copy=*/true);
}

torch::Tensor points_to_tensor(const Eigen::Matrix3Xd& points, torch::ScalarType dtype) {
  torch::Tensor out = torch::empty({points.cols(), 3}, torch::kFloat64);
  if (points.cols() > 0) {
    std::memcpy(out.data_ptr<double>(), points.data(), sizeof(double) * 3 * points.cols());
  }
  return out.to(dtype);
}

bool is_rigid(const Eigen::Matrix4d& T, double tol) {
  if (!T.allFinite()) return false;
  const Eigen::Vector4d last_row(0, 0, 0, 1);
  if ((T.row(3).transpose() - last_row).cwiseAbs().maxCoeff() > tol) return false;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  return std::abs(R.determinant() - 1.0) <= tol;
}

}  // namespace higs
