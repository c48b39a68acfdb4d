// GridSpec for a local map: the axis-aligned box around the observed points
// plus a margin, with the default geometry levels by default (dense
// 0.5 m / 0.1 m, 4 features each; Sec. 4.1.3 of the paper).
#pragma once
#include <torch/types.h>

#include <vector>

#include "core/base/config.h"
#include "core/grid/grid_spec.h"

namespace higs {

struct GridBuilderConfig {
  // Room around the observed points: covers the samples up to
  // dist_behind_surface and the near-surface band on the far side of walls.
  double margin_m = 0.3;
  std::vector<LevelSpec> levels{{0.5, 4, false}, {0.1, 4, false}};
  int64_t max_points = 200000;     // subsample used for the bounds
  double max_extent_m = 200.0;     // refuse absurd boxes (bad depth or poses)
  // Sparse levels store features only for the vertices of cells within
  // sparse_distance_m of an observed surface point (of at most sparse_points
  // drawn from all of them); elsewhere the level adds nothing (Sec. 4.1).
  double sparse_distance_m = 0.2;
  int64_t sparse_points = 1000000;

  static GridBuilderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// points: [N,3] float32 observed surface points (world = submap frame), N > 0.
// The bounds snap outwards to multiples of the coarsest voxel so that maps of
// the same place share lattice vertices. Throws higs::Error when N = 0 or the
// box exceeds max_extent_m.
GridSpec build_grid_spec(const torch::Tensor& points, const GridBuilderConfig& config);

}  // namespace higs
