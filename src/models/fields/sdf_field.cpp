#include "models/fields/sdf_field.h"

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "core/geometry/eigen_bridge.h"

#include <Eigen/LU>

namespace higs {

SdfFieldImpl::SdfFieldImpl(HierarchicalGrid grid, SdfDecoder decoder,
                           const Eigen::Matrix4d& T_world_submap)
    : grid_(register_module("grid", grid)),
      decoder_(register_module("decoder", decoder)),
      T_world_submap_(T_world_submap) {
  if (decoder_->config().input_dim != grid_->spec().total_feature_dim()) {
    throw Error("SdfField: decoder input_dim " + std::to_string(decoder_->config().input_dim) +
                " does not match the grid's feature width " +
                std::to_string(grid_->spec().total_feature_dim()));
  }
  const Eigen::Matrix4d T = T_world_submap.inverse();
  R_submap_world_ = register_buffer("R_submap_world", to_tensor(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), torch::kFloat32));
  t_submap_world_ = register_buffer("t_submap_world", torch::tensor({T(0, 3), T(1, 3), T(2, 3)}, torch::kFloat64).to(torch::kFloat32));
}

int64_t SdfFieldImpl::memory_bytes() const {
  int64_t bytes = grid_->total_memory_bytes();
  for (const auto& p : decoder_->parameters()) bytes += p.numel() * int64_t(p.element_size());
  return bytes;
}

torch::Tensor SdfFieldImpl::to_submap(const torch::Tensor& p) const {
  TORCH_CHECK(p.dim() == 2 && p.size(1) == 3, "SdfField: points must be [N,3], got ",
              shape_string(p));
  return torch::addmm(t_submap_world_.to(p.dtype()), p, R_submap_world_.to(p.dtype()).t());
}

torch::Tensor SdfFieldImpl::forward(const torch::Tensor& points_world) {
  return decoder_->forward(grid_->query(to_submap(points_world)));
}

std::pair<torch::Tensor, torch::Tensor> SdfFieldImpl::sdf_and_gradient(
    const torch::Tensor& points_world) {
  auto x = points_world.detach().clone().requires_grad_(true);
  auto sdf = forward(x);
  auto grad = torch::autograd::grad({sdf.sum()}, {x})[0];
  return {sdf.detach(), grad.detach()};
}

torch::Tensor SdfFieldImpl::sdf_no_grad(const torch::Tensor& points_world, int64_t chunk) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < points_world.size(0); i += chunk) {
    out.push_back(forward(points_world.slice(0, i, std::min(i + chunk, points_world.size(0)))));
  }
  return out.empty() ? torch::zeros({0}, points_world.options()) : torch::cat(out);
}

}  // namespace higs
