// Uniform sampling of points on a triangle mesh surface.
#pragma once
#include <torch/types.h>

#include <cstdint>

#include "core/mesh/mesh.h"

namespace higs {

struct SurfaceSamples {
  torch::Tensor points;    // [N,3] float32, mesh frame
  torch::Tensor face_ids;  // [N] int64, face each point lies on
};

// Draws `num_points` points uniformly by area over the surface of `mesh`
// (faces [F,3] int64 with positive total area), reproducibly from `seed`.
// Throws higs::Error when the mesh has no area.
SurfaceSamples sample_surface(const TriangleMesh& mesh, int64_t num_points, uint64_t seed);

}  // namespace higs
