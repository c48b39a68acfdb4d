// The "observed" grid of an SDF map (models/sdf_map_io.h): one dense level
// of one feature over the map's bounds, 1 at the 8 vertices of every cell
// that held a supervision sample (free space or surface), 0 elsewhere. A
// point then counts as observed (observed_mask) when its whole cell was
// visited, which keeps meshing and evaluation inside observed space instead
// of extrapolating the decoder into unseen regions.
#pragma once
#include <torch/types.h>

#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"

namespace higs {

class ObservedGridBuilder {
 public:
  // Same bounds as `map_spec`, lattice spacing voxel_size_m.
  ObservedGridBuilder(const GridSpec& map_spec, double voxel_size_m);

  // points: [N,3] float32, grid frame. Points outside the bounds are ignored.
  void add(const torch::Tensor& points);

  // Moves the marks onto the bounds of `map_spec` (a grown map, whose bounds
  // differ from the old ones by whole lattice voxels): marks inside both
  // boxes are kept, new cells start unvisited. Throws higs::Error when the
  // lattices do not line up.
  void regrid(const GridSpec& map_spec);

  // points: [N,3] float, grid frame -> [N] bool: the point's cell held a
  // sample (false outside the bounds). A cell lookup, no grid is built.
  torch::Tensor visited(const torch::Tensor& points) const;

  // Fraction of lattice vertices marked so far.
  double fraction_observed() const;

  // The grid: one dense level {voxel_size_m, 1 feature}, values 0 / 1.
  HierarchicalGrid build() const;
  const GridSpec& spec() const { return spec_; }

 private:
  GridSpec spec_;
  // Visited cells [(X-1)*(Y-1)*(Z-1)] uint8; vertices are derived in build()
  // (a vertex is marked when any cell around it was visited), so add() is
  // one scatter per batch.
  torch::Tensor cells_;
};

}  // namespace higs
