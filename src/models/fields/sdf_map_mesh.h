// The one mesher of SDF maps and other fields: marching cubes
// (core/mesh/marching_cubes.h) limited to observed space and made cheap. The
// field is first decoded at the vertices of a coarse lattice (the observed
// grid's, 0.1 m by default); only the fine marching-cubes lattice points in
// cells that are observed (all 8 vertices marked) and near the level set
// (some vertex within band_m of it) are decoded, in batches through the
// fused grid query without autograd. Everything else is invalid, so it
// yields no triangles: it is either unobserved or too far from the surface
// to hold one. The work grows with the surface area, not with the box.
// `higs_infer map`, `higs_infer mesh` and the
// benchmarks all mesh through here, so they give the same mesh of one map.
#pragma once
#include "core/base/point_function.h"
#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"
#include "core/mesh/marching_cubes.h"
#include "core/mesh/mesh.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

// |SDF - iso| at a coarse vertex below which its cells may hold surface; 0 =
// two coarse voxels (a safe bound for a field that changes at most ~1 m per m).
constexpr double kAutoMeshBand = 0.0;

// The map's field over its grid bounds (submap frame), coarse lattice = the
// observed grid's; vertices and normals are returned in the world frame.
// A map of several submaps is meshed through its fused field
// (fused_sdf_field.h) on a world-frame lattice over the box around all
// submaps; a coarse vertex is observed when some submap observed it.
TriangleMesh extract_sdf_map_mesh(const SdfMap& map, const MarchingCubesConfig& config,
                                  double band_m = kAutoMeshBand);

// Any field (e.g. the MLP baseline) over the box of `spec`, points in the
// frame of `spec`: the coarse lattice is `observed`'s level 0 when given
// (every cell counts as observed when it is null), else spec's finest level.
TriangleMesh extract_field_mesh(const PointFunction& sdf, const GridSpec& spec,
                                const HierarchicalGrid& observed, const MarchingCubesConfig& config,
                                double band_m = kAutoMeshBand);

}  // namespace higs
