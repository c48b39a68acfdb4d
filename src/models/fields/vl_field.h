// A continuous vision-language field (Sec. 3.1 of the paper): a sparse
// hierarchical grid (2 levels, 0.5 m / 0.1 m x 64 features, allocated near
// observed surface) decoded by the VL decoder, h_vl(x) = D_vl(f(T_submap_world x)).
// Points in cells without allocated vertices read zero features, so the field
// is only meaningful near the surface it was mapped from (observed(points)).
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <Eigen/Core>

#include "core/grid/hierarchical_grid.h"
#include "models/decoders/vl_decoder.h"

namespace higs {

class VlFieldImpl : public torch::nn::Module {
 public:
  // The decoder's input_dim must equal grid->spec().total_feature_dim().
  VlFieldImpl(HierarchicalGrid grid, VlDecoder decoder,
              const Eigen::Matrix4d& T_world_submap = Eigen::Matrix4d::Identity());

  // points: [N,3] float32, world -> [N, 768] decoded features (unnormalised;
  // differentiable in the grid features).
  torch::Tensor forward(const torch::Tensor& points_world);
  // Unit-norm decoded features [N, 768] in chunks under NoGradGuard.
  torch::Tensor features_no_grad(const torch::Tensor& points_world, int64_t chunk = 1 << 14);
  // [N] bool: true where every level's cell around the point has all 8
  // vertices allocated (the field was mapped there).
  torch::Tensor observed(const torch::Tensor& points_world) const;

  HierarchicalGrid& grid() { return grid_; }
  const HierarchicalGrid& grid() const { return grid_; }
  VlDecoder& decoder() { return decoder_; }
  const VlDecoder& decoder() const { return decoder_; }
  const Eigen::Matrix4d& T_world_submap() const { return T_world_submap_; }

 private:
  torch::Tensor to_submap(const torch::Tensor& points_world) const;

  HierarchicalGrid grid_;
  VlDecoder decoder_;
  Eigen::Matrix4d T_world_submap_;
  torch::Tensor R_submap_world_, t_submap_world_;  // buffers [3,3], [3] float32
};

TORCH_MODULE(VlField);

// Which cells of a sparse level are fully allocated at `points` (grid frame):
// [N] bool, false outside the level's lattice. Dense levels: inside = true.
torch::Tensor level_cells_allocated(const HierarchicalGrid& grid, int level,
                                    const torch::Tensor& points);

// Colours of `points` from the first three principal components of the
// decoded, unit VL features (the paper's Fig. 1 picture): PCA over a seeded
// subset of at most `pca_points` points, every component scaled from its
// 2nd-98th percentile to [0, 255]. points [N,3] world -> [N,3] uint8.
torch::Tensor vl_pca_colors(VlField& field, const torch::Tensor& points_world, int64_t pca_points = 20000);

}  // namespace higs
