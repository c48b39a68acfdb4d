// Conversions between torch tensors and Eigen types (poses, rotations, point
// sets), and a rigidity check for 4x4 transforms. Tensors are copied: torch
// stores row-major, Eigen column-major by default, so no memory is shared.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <vector>

namespace higs {

// T: [4,4] any floating dtype / device -> Eigen (double).
Eigen::Matrix4d to_eigen_matrix4(const torch::Tensor& T);
// T: [B,4,4] -> B matrices.
std::vector<Eigen::Matrix4d> to_eigen_matrix4_batch(const torch::Tensor& T);
// R: [3,3] -> Eigen (double).
Eigen::Matrix3d to_eigen_matrix3(const torch::Tensor& R);
// points: [N,3] -> 3xN (one point per column).
Eigen::Matrix3Xd to_eigen_points(const torch::Tensor& points);

// -> [4,4] CPU tensor of `dtype`.
torch::Tensor to_tensor(const Eigen::Matrix4d& T, torch::ScalarType dtype = torch::kFloat64);
// -> [B,4,4] CPU tensor of `dtype` (B = Ts.size(), may be 0).
torch::Tensor to_tensor(const std::vector<Eigen::Matrix4d>& Ts,
                        torch::ScalarType dtype = torch::kFloat64);
// -> [3,3] CPU tensor of `dtype`.
torch::Tensor to_tensor(const Eigen::Matrix3d& R, torch::ScalarType dtype = torch::kFloat64);
// 3xN -> points [N,3] CPU tensor of `dtype`.
torch::Tensor points_to_tensor(const Eigen::Matrix3Xd& points,
                               torch::ScalarType dtype = torch::kFloat32);

// True when T is a finite rigid transform: R^T R = I and det R = +1 within
// `tol` (max abs entry error), and the last row is 0 0 0 1 within `tol`.
bool is_rigid(const Eigen::Matrix4d& T, double tol = 1e-6);

}  // namespace higs
