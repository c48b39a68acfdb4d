// A continuous SDF map: a hierarchical grid (Definition 1) decoded by the SDF
// decoder (Eq. 2), h(x) = D_theta(f(T_submap_world x)). The unit that mapping
// optimises, that meshing, querying and export read.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <Eigen/Core>

#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"

namespace higs {

class SdfFieldImpl : public torch::nn::Module {
 public:
  // The decoder's input_dim must equal grid->spec().total_feature_dim().
  SdfFieldImpl(HierarchicalGrid grid, SdfDecoder decoder,
               const Eigen::Matrix4d& T_world_submap = Eigen::Matrix4d::Identity());

  // points: [N,3] float32, world frame -> SDF [N] metres (differentiable in
  // the grid features, the decoder and the points).
  torch::Tensor forward(const torch::Tensor& points_world);
  // SDF [N] and its spatial gradient [N,3] (autograd through the fused
  // query's point gradient); no graph is kept.
  std::pair<torch::Tensor, torch::Tensor> sdf_and_gradient(const torch::Tensor& points_world);
  // SDF in chunks under NoGradGuard, for meshing and slices of many points.
  torch::Tensor sdf_no_grad(const torch::Tensor& points_world, int64_t chunk = 1 << 18);

  // What the map holds: the grid's features and lookup tensors plus the
  // decoder's parameters, in bytes.
  int64_t memory_bytes() const;

  HierarchicalGrid& grid() { return grid_; }
  const HierarchicalGrid& grid() const { return grid_; }
  SdfDecoder& decoder() { return decoder_; }
  const SdfDecoder& decoder() const { return decoder_; }
  const Eigen::Matrix4d& T_world_submap() const { return T_world_submap_; }

 private:
  torch::Tensor to_submap(const torch::Tensor& points_world) const;

  HierarchicalGrid grid_;
  SdfDecoder decoder_;
  Eigen::Matrix4d T_world_submap_;
  torch::Tensor R_submap_world_, t_submap_world_;  // buffers [3,3], [3]
};

TORCH_MODULE(SdfField);

}  // namespace higs
