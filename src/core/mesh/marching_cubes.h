// Marching cubes over a signed distance field sampled on a regular lattice
// (Lorensen & Cline 1987). The field is evaluated slab by slab along z, in
// batches of at most `chunk_vertices` points, so a large lattice never needs
// one giant tensor; only two lattice layers of values and edge ids are kept.
#pragma once
#include <Eigen/Core>
#include <torch/types.h>

#include <functional>
#include <string>

#include "core/base/config.h"
#include "core/mesh/mesh.h"

namespace higs {

// What the field returns for one batch of points.
struct SdfBatch {
  torch::Tensor sdf;    // [N] float (any floating dtype), signed distance, > 0 outside
  torch::Tensor valid;  // [N] bool, true where the field was observed; undefined = all valid
};

// points: [N,3] float32, lattice frame (CPU) -> SdfBatch for those points.
using SdfFunction = std::function<SdfBatch(const torch::Tensor& points)>;

struct MarchingCubesConfig {
  double voxel_size_m = 0.05;      // lattice spacing
  int64_t chunk_vertices = 1 << 20;  // lattice points per SDF batch
  double iso = 0.0;                // level set extracted
  bool compute_normals = true;     // area-weighted vertex normals on the output

  static MarchingCubesConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

// Extracts the iso-surface of `sdf` inside [bounds_min, bounds_max]. Lattice
// point (i,j,k) sits at bounds_min + (i,j,k) * voxel_size_m; the lattice has
// ceil(extent / voxel) + 1 points per axis, so it covers bounds_max.
// Only cubes whose 8 corners are valid (and finite) produce triangles.
// Output: vertices [V,3] float32 (one per crossed lattice edge, welded),
// faces [F,3] int64 counter-clockwise seen from the positive side (face
// normals point towards increasing SDF), normals [V,3] when requested.
// The result does not depend on chunk_vertices.
TriangleMesh extract_mesh(const SdfFunction& sdf, const Eigen::Vector3d& bounds_min,
                          const Eigen::Vector3d& bounds_max, const MarchingCubesConfig& config);

// Same surface from a dense lattice already in memory.
// sdf: [nx,ny,nz] float32 indexed (x,y,z); valid: [nx,ny,nz] bool or undefined.
TriangleMesh extract_mesh_from_volume(const torch::Tensor& sdf, const torch::Tensor& valid,
                                      const Eigen::Vector3d& origin, double voxel_size_m,
                                      double iso = 0.0, bool compute_normals = true);

}  // namespace higs
