// Ground-truth triangle mesh of a synthetic world: the background rectangles
// (room walls, floor, ceiling seen from inside, or the outdoor ground) and
// every primitive (cylinders and spheres tessellated), with per-vertex colours
// and flat normals. Faces are counter-clockwise seen from the free space.
#pragma once
#include "core/base/config.h"
#include "core/mesh/mesh.h"
#include "core/synth/geometry.h"
#include "core/synth/types.h"

namespace higs::synth {

struct MeshTessellation {
  int cylinder_segments = 32;
  int sphere_rings = 12;     // latitude bands
  int sphere_segments = 24;  // longitude bands
};

// vertices [V,3] float32 world, faces [F,3] int64, colors [V,3] uint8, normals [V,3] float32.
TriangleMesh geometry_mesh(const SynthGeometry& g, const MeshTessellation& tess = {});
TriangleMesh scene_mesh(const IndoorScene& scene, const MeshTessellation& tess = {});

// Per-face background/instance label of geometry_mesh's faces ([F] int32),
// in the same order (instance id >= 0 or BackgroundId).
torch::Tensor geometry_mesh_face_labels(const SynthGeometry& g, const MeshTessellation& tess = {});

}  // namespace higs::synth
