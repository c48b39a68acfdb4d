// Mesh of an SDF map: marching cubes (core/marching_cubes.h) over the SDF
// grid's bounds in the submap frame, cubes restricted to observed space
// (observed_mask of models/sdf_map_io.h), vertices and normals returned in
// the world frame.
#pragma once
#include "core/mesh/marching_cubes.h"
#include "core/mesh/mesh.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

// Evaluates the field under NoGradGuard in batches of config.chunk_vertices.
TriangleMesh extract_sdf_map_mesh(const SdfMap& map, const MarchingCubesConfig& config);

}  // namespace higs
