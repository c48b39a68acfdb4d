// The world field of a map of several submaps (Submap Fusion, Sec. 3.4.2 of
// the paper): at a world point x the features of every submap that holds x
// are averaged, each queried at (T_world_submap)^-1 x, and the shared
// decoder reads the average:
//   h(x) = D( sum_s w_s(x) f_s(T_submap_world x) / sum_s w_s(x) ).
// The paper's weights are binary, 1 when the submap's box holds x. Here a
// submap with an observed grid (sdf_map_io.h) counts only where it observed
// x, as long as some submap did: a submap's box reaches past what it saw
// (margins, grid growth), and its features there are still the random
// initialisation, which would pull the average away from the observing
// submaps. Where no submap observed x the box weights apply; outside every
// box the features are zero, as a single grid gives. With one submap the
// field is exactly that submap's SdfField.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "core/grid/hierarchical_grid.h"
#include "models/fields/sdf_field.h"

namespace higs {

class FusedSdfFieldImpl : public torch::nn::Module {
 public:
  // submaps: one SdfField each (own grid and T_world_submap, one shared
  // decoder); observed: one per submap, entries may be null.
  FusedSdfFieldImpl(std::vector<SdfField> submaps, std::vector<HierarchicalGrid> observed);

  int num_submaps() const { return int(submaps_.size()); }
  // points: [N,3] float32, world -> averaged features [N, D] (differentiable).
  torch::Tensor features(const torch::Tensor& points_world);
  // -> SDF [N] metres (differentiable in features, decoder and points).
  torch::Tensor forward(const torch::Tensor& points_world);
  std::pair<torch::Tensor, torch::Tensor> sdf_and_gradient(const torch::Tensor& points_world);
  torch::Tensor sdf_no_grad(const torch::Tensor& points_world, int64_t chunk = 1 << 18);
  // [N] bool: inside the box of some submap / observed by some submap
  // (all 8 vertices of its observed cell marked; box test without one).
  torch::Tensor inside_any(const torch::Tensor& points_world) const;
  torch::Tensor observed_any(const torch::Tensor& points_world) const;

  // The world-frame axis-aligned box around every submap's (rotated) box.
  std::pair<Eigen::Vector3d, Eigen::Vector3d> world_bounds() const;

  SdfField& submap(int i) { return submaps_.at(size_t(i)); }
  const HierarchicalGrid& observed(int i) const { return observed_.at(size_t(i)); }
  SdfDecoder& decoder() { return submaps_.front()->decoder(); }

 private:
  // Per submap: points in its frame, box mask, observed mask.
  torch::Tensor to_submap(int s, const torch::Tensor& points_world) const;
  torch::Tensor inside_box(int s, const torch::Tensor& p_submap) const;
  torch::Tensor observed_at(int s, const torch::Tensor& p_submap) const;

  std::vector<SdfField> submaps_;
  std::vector<HierarchicalGrid> observed_;
};

TORCH_MODULE(FusedSdfField);

}  // namespace higs
