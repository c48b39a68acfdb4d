// Growing a submap's grid (local SLAM, Sec. 3.4.1 of the paper): when a frame
// sees beyond the dense grid, the grid is reallocated over the larger box and
// the features already optimised are copied to the same vertex positions, so
// the field inside the old box is unchanged.
#pragma once
#include <Eigen/Core>

#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"

namespace higs {

// The bounds of `spec` extended to hold [lo, hi] (submap frame), snapped
// outwards to multiples of the coarsest voxel as build_grid_spec snaps them,
// so every level's lattice keeps its vertices. Unchanged bounds when the box
// already holds [lo, hi].
GridSpec grown_spec(const GridSpec& spec, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// True when [lo, hi] lies inside the bounds of `spec`.
bool spec_contains(const GridSpec& spec, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// A new grid over `spec` (same levels as grid's, bounds a whole number of
// voxels of every level away) with grid's features at the same positions;
// vertices outside the old box start as `init` says (dense levels) or
// unallocated (sparse levels). Level flags (enabled, frozen) carry over.
// Throws higs::Error when the levels differ or the lattices do not line up.
HierarchicalGrid grow_grid(const HierarchicalGrid& grid, const GridSpec& spec,
                           const GridInitConfig& init);

}  // namespace higs
