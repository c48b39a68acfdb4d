// Marching cubes over an SDF map, limited to observed space and made cheap:
// the field is first decoded at the vertices of a coarse lattice (the
// observed grid's, 0.1 m by default); only cells that are observed (all 8
// vertices marked) and near the zero level set (some vertex within
// band_m of it, dilated by one cell) are decoded at the fine marching-cubes
// lattice. Everything else is invalid, so it yields no triangles: it is
// either unobserved or too far from the surface to hold one.
#pragma once
#include <functional>

#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"
#include "core/mesh/mesh.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

struct ObservedMeshConfig {
  double voxel_size_m = 0.02;  // marching-cubes lattice spacing
  // |SDF| at a coarse vertex below which its cells may hold surface; 0 = two
  // coarse voxels (a safe bound for a field that changes at most ~1 m per m).
  double band_m = 0.0;
};

// The map's field over its grid bounds, coarse lattice = the observed grid's.
TriangleMesh extract_observed_mesh(const SdfMap& map, const ObservedMeshConfig& config);

// points: [N,3] float32 -> SDF [N] float32, evaluated without autograd.
using SdfQuery = std::function<torch::Tensor(const torch::Tensor& points)>;

// Any field (e.g. the MLP baseline) over the box of `spec`: the coarse lattice
// is `observed`'s level 0 when given (every cell counts as observed when it
// is null), else spec's finest level.
TriangleMesh extract_observed_mesh(const SdfQuery& sdf, const GridSpec& spec,
                                   const HierarchicalGrid& observed, const ObservedMeshConfig& config);

}  // namespace higs
