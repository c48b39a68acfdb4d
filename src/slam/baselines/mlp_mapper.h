// The iSDF-style baseline of the mapping benchmark (Ortiz et al., RSS 2022):
// one MLP with positional encoding over the whole scene (models/isdf_mlp.h),
// trained from scratch with the same rays, samples and costs as grid mapping
// (the epoch loop of sdf_fit.h), for 100 epochs by default as the paper's
// baselines. The optimiser is iSDF's: AdamW, learning rate 0.0013, weight
// decay 0.012 (its replicaCAD configuration). The scene bounds, the MLP's
// centre and the observed grid come from the same box as the grid map
// (grid_builder.h), so both are meshed and evaluated over the same region.
#pragma once
#include <torch/types.h>

#include "core/base/config.h"
#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"
#include "models/baselines/isdf_mlp.h"
#include "slam/mapping/grid_builder.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_fit.h"

namespace higs {

struct MlpMappingConfig : SdfFitSchedule {
  MlpMappingConfig() { epochs = 100; }
  double learning_rate = 0.0013;
  double weight_decay = 0.012;
  double observed_voxel_m = 0.1;  // observed-grid spacing (the grid map's finest level)
  GridBuilderConfig bounds;       // only the box is used (margin, extent guard)
  IsdfMlpConfig mlp;

  static MlpMappingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct MlpMappingResult : SdfFitHistory {
  IsdfMlp mlp{nullptr};                // eval mode after fitting
  GridSpec bounds;                     // the box (levels: the grid builder's)
  HierarchicalGrid observed{nullptr};  // see slam/observed_grid.h
  MappingTimings timings;
  int64_t parameter_bytes() const;     // the MLP's weights: its map memory
  // points: [N,3] float32 world -> SDF [N], without autograd, in chunks.
  torch::Tensor sdf_no_grad(const torch::Tensor& points, int64_t chunk = 1 << 16) const;
};

// Fits an IsdfMlp to the rays of `bank`. Seeds torch's default generator with
// config.seed for the weight initialisation.
MlpMappingResult map_mlp(const RayBank& bank, const MlpMappingConfig& config);

}  // namespace higs
