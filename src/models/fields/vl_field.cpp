#include "models/fields/vl_field.h"

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "core/base/unit_rows.h"
#include "core/geometry/eigen_bridge.h"

#include <Eigen/LU>

#include <ATen/CPUGeneratorImpl.h>

namespace higs {

VlFieldImpl::VlFieldImpl(HierarchicalGrid grid, VlDecoder decoder, const Eigen::Matrix4d& T_world_submap)
    : grid_(register_module("grid", grid)),
      decoder_(register_module("decoder", decoder)),
      T_world_submap_(T_world_submap) {
  if (decoder_->config().input_dim != grid_->spec().total_feature_dim()) {
    throw Error("VlField: VL decoder input_dim " + std::to_string(decoder_->config().input_dim) +
                " does not match the VL grid's feature width " +
                std::to_string(grid_->spec().total_feature_dim()));
  }
  const Eigen::Matrix4d T = T_world_submap.inverse();
  R_submap_world_ = register_buffer("R_submap_world", to_tensor(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), torch::kFloat32));
  t_submap_world_ = register_buffer("t_submap_world", torch::tensor({T(0, 3), T(1, 3), T(2, 3)}, torch::kFloat64).to(torch::kFloat32));
}

torch::Tensor VlFieldImpl::to_submap(const torch::Tensor& p) const {
  TORCH_CHECK(p.dim() == 2 && p.size(1) == 3, "VlField: points must be [N,3], got ", shape_string(p));
  return torch::addmm(t_submap_world_.to(p.dtype()), p, R_submap_world_.to(p.dtype()).t());
}

torch::Tensor VlFieldImpl::forward(const torch::Tensor& points_world) {
  return decoder_->forward(grid_->query(to_submap(points_world)));
}

torch::Tensor VlFieldImpl::features_no_grad(const torch::Tensor& points_world, int64_t chunk) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < points_world.size(0); i += chunk) {
    const auto f = forward(points_world.slice(0, i, std::min(i + chunk, points_world.size(0))));
    out.push_back(unit_rows(f));
  }
  return out.empty() ? torch::zeros({0, decoder_->config().output_dim}, points_world.options())
                     : torch::cat(out);
}

torch::Tensor VlFieldImpl::observed(const torch::Tensor& points_world) const {
  const auto p = to_submap(points_world);
  auto ok = torch::ones({p.size(0)}, torch::kBool);
  for (int l = 0; l < grid_->num_levels(); ++l) ok &= level_cells_allocated(grid_, l, p);
  return ok;
}

torch::Tensor level_cells_allocated(const HierarchicalGrid& grid, int level, const torch::Tensor& points) {
  check_tensor(points, "points", {-1, 3});
  const GridSpec& spec = grid->spec();
  const auto res = spec.resolution(level);
  const double voxel = spec.levels[size_t(level)].voxel_size_m;
  const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()},
                                torch::kFloat64);
  // The fused query's rules (core/grid/grid_query.h): inside the bounds, lower
  // cell corner floor((x - min) / voxel) clamped to the last cell.
  const auto p = points.to(torch::kFloat64);
  const auto bmax = torch::tensor({spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()}, torch::kFloat64);
  auto inside = ((p >= lo) & (p <= bmax)).all(1);
  const auto hi = torch::tensor({res[0] - 2, res[1] - 2, res[2] - 2}, torch::kInt64);
  const auto index = grid->level_index(level);
  if (!index.defined()) return inside;
  const auto c = ((p - lo) / voxel).nan_to_num(0.0).floor().to(torch::kInt64).clamp_min(0).minimum(hi);
  auto all = inside.clone();
  for (int corner = 0; corner < 8; ++corner) {
    const auto v = c + torch::tensor({(corner >> 2) & 1, (corner >> 1) & 1, corner & 1}, torch::kInt64);
    const auto flat = (v.select(1, 0) * res[1] + v.select(1, 1)) * res[2] + v.select(1, 2);
    all &= index.reshape({-1}).index_select(0, flat) >= 0;
  }
  return all;
}

torch::Tensor vl_pca_colors(VlField& field, const torch::Tensor& points_world, int64_t pca_points) {
  check_tensor(points_world, "points", {-1, 3}, torch::kFloat32);
  const int64_t n = points_world.size(0);
  if (n == 0) return torch::zeros({0, 3}, torch::kUInt8);
  const auto f = field->features_no_grad(points_world).to(torch::kFloat64);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(0);
  const auto subset = n > pca_points ? torch::randperm(n, gen).slice(0, 0, pca_points) : torch::arange(n);
  const auto s = f.index_select(0, subset);
  const auto mean = s.mean(0, true);
  // Principal axes: eigenvectors of the covariance, largest first.
  const auto cov = (s - mean).t().matmul(s - mean) / double(std::max<int64_t>(1, s.size(0) - 1));
  const auto eig = at::linalg_eigh(cov);
  const auto axes = std::get<1>(eig).flip({1}).slice(1, 0, 3);
  const auto proj = (f - mean).matmul(axes);  // [N,3]
  const auto ps = proj.index_select(0, subset);
  const auto lo = std::get<0>(ps.kthvalue(std::max<int64_t>(1, int64_t(0.02 * double(ps.size(0)))), 0));
  const auto hi = std::get<0>(ps.kthvalue(std::max<int64_t>(1, int64_t(0.98 * double(ps.size(0)))), 0));
  const auto t = ((proj - lo) / (hi - lo).clamp_min(1e-9)).clamp(0, 1);
  return (t * 255).round().to(torch::kUInt8).contiguous();
}

}  // namespace higs
