// The input of the grounding network (Sec. 3.3.1: "we use the fine-level
// grid as the input"): one row per allocated vertex of the fine VL level
// with its VL features f_i (both levels queried at the vertex), its SDF
// features d_i (the SDF grid queried there), its position c_i, its lattice
// index v_i and its neighbours on the lattice. Built from a map, or from a
// raw lifted cloud voxelised at the same spacing (the "raw point cloud" row
// of Table 2: one row per occupied voxel, c_i the mean point, f_i the mean
// feature, no SDF features).
#pragma once
#include <torch/types.h>

#include <Eigen/Core>

#include "models/fields/sdf_map_io.h"
#include "models/grounding/grounding_decoder.h"

namespace higs {

struct GroundingScene {
  torch::Tensor vl;               // [G, D] float32 (float16 where a room stores decoded features; see below)
  torch::Tensor sdf;              // [G, 8] float32; undefined for a raw cloud
  torch::Tensor coords;           // [G,3] float32 world: vertex positions (map) or voxel means (cloud)
  torch::Tensor centroid_offset;  // [G,3] float32: (c_i - v_i) / voxel (0 for map vertices)
  torch::Tensor ijk;              // [G,3] int64 lattice index v_i (unique rows)
  torch::Tensor neighbours;       // [G,27] int64 (hash_neighbours, radius 1)
  // [G,3] float32 world: each map vertex moved onto the SDF's zero level
  // set (project_to_surface; set by the grounding rooms of training and
  // evaluation, not by grounding_scene_from_map, which `ground` calls on
  // every query); undefined for a raw cloud (its coords are
  // means of surface points already). Not a network input: boxes from a
  // proposal's mask read it (a lattice vertex lies up to half a voxel off
  // the surface, much of a small object's box).
  torch::Tensor surface;
  double voxel_m = 0.1;
  // Lattice frame: cell (i,j,k) holds the points x with
  // floor((T_lattice_world x - cell_origin) / voxel) = (i,j,k).
  Eigen::Matrix4d T_lattice_world = Eigen::Matrix4d::Identity();
  Eigen::Vector3d cell_origin = Eigen::Vector3d::Zero();

  int64_t size() const { return vl.defined() ? vl.size(0) : 0; }
  // centre of the coordinates' bounding box and its largest half extent.
  SceneFrame frame() const;
  // Bytes of the network's input tensors (vl, sdf, coords).
  int64_t input_bytes() const;
};

// The fine level of submap `submap`'s VL grid (the last level), with the
// SDF grid's features at the same vertices. Throws higs::Error naming
// `what` when the submap has no VL grid or its last level is empty.
GroundingScene grounding_scene_from_map(const SdfMap& map, const std::string& what, size_t submap = 0);

// Two Newton steps x <- x - s(x) grad s / |grad s|^2 of the field's SDF from
// points [N,3] (world), each step clamped to max_step_m, in chunks of 16384;
// a point whose gradient vanishes, or which is still more than half a step
// off the surface after them (free or unobserved space), stays where it was.
torch::Tensor project_to_surface(SdfField& field, const torch::Tensor& points, double max_step_m);

// points [N,3] float32 world, features [N,D] float32 -> one row per occupied
// cell of voxel_m (lattice anchored at the origin), mean position, unit mean
// feature, centroid offset from the cell centre in voxels.
GroundingScene grounding_scene_from_cloud(const torch::Tensor& points, const torch::Tensor& features, double voxel_m);

// The scene with f_i replaced by the VL decoder's unit output at the vertex
// (GroundingNetConfig::vl_input "decoded"): [G, 768], decoded in chunks of
// 8192 rows without gradient, stored as `storage` (float16 halves the
// memory of the rooms a training run holds; subsample_scene returns
// float32). Throws higs::Error when the decoder's input width is not D.
GroundingScene decode_scene_features(const GroundingScene& scene, VlDecoder decoder,
                                     torch::ScalarType storage = torch::kFloat32);

// At most max_vertices rows of `scene`, drawn uniformly without replacement
// from `seed` (all rows, in order, when it has no more), neighbours
// recomputed among them; vl as float32. kept (optional): [G'] int64 rows
// of `scene`.
GroundingScene subsample_scene(const GroundingScene& scene, int64_t max_vertices, uint64_t seed,
                               torch::Tensor* kept = nullptr);

// [G] float32: 1 where a point of `points` ([P,3] float32 world) lies in the
// vertex's cell, else 0.
torch::Tensor vertex_mask_of_points(const GroundingScene& scene, const torch::Tensor& points);

}  // namespace higs
