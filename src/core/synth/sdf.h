// Exact signed distance of the synthetic world.
//
// Sign convention: positive in free space, negative inside solids.
//   sdf(x) = min(sdf_background(x), min_k sdf_object_k(x))
// sdf_background is the signed distance to the boundary of the free space
// (indoor: positive inside the union of the rooms, negative beyond walls,
// floor and ceiling; outdoor: z - ground_z). sdf_object is the union (min) of
// the exact primitive SDFs. The result is the exact Euclidean distance to the
// nearest surface everywhere in free space and beyond the walls; inside an
// object made of overlapping parts it is a lower bound of the depth (the min
// of the parts' SDFs), the usual property of a union by min.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>

#include "core/synth/geometry.h"
#include "core/synth/types.h"

namespace higs::synth {

// Exact SDFs of the primitives, following Inigo Quilez, "distance functions"
// (https://iquilezles.org/articles/distfunctions/): sdBox, sdCappedCylinder
// (vertical), sdSphere, evaluated in the primitive's yaw-rotated frame.
double primitive_sdf(const Primitive& prim, const Eigen::Vector3d& p_world);

// Signed distance to the background surfaces (see the convention above).
double background_sdf(const SynthGeometry& g, const Eigen::Vector3d& p_world);

// points: [N,3] float32, world frame -> [N] float32 signed distance (metres).
// Parallel over points; objects whose AABB is farther than the best distance
// so far are skipped (the AABB distance bounds the object distance from below).
torch::Tensor geometry_sdf(const SynthGeometry& g, const torch::Tensor& points);

// Same for an indoor scene (compiles it first; cheap).
torch::Tensor scene_sdf(const IndoorScene& scene, const torch::Tensor& points);

// Per-object SDF only (no background): points [N,3] float32 -> [N] float32,
// +inf when the scene has no objects.
torch::Tensor objects_sdf(const SynthGeometry& g, const torch::Tensor& points);

}  // namespace higs::synth
