// Marching cubes over a signed distance field sampled on a regular lattice
// (Lorensen & Cline 1987). The field is evaluated slab by slab along z, in
// batches of at most `chunk_vertices` points, so a large lattice never needs
// one giant tensor; only two lattice layers of values and edge ids are kept.
#pragma once
#include <Eigen/Core>
#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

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
//
// With `cells`, the field is evaluated only at lattice points inside a
// flagged cell of that (coarser) mask (a point on a cell face belongs to the
// upper cell, on the mask's upper face to the last one), so only cubes whose
// 8 corners all lie in flagged cells can produce triangles. The other points
// are invalid without a call to `sdf`, so the work scales with the flagged
// region (a band around the surface), not with the box.
struct CellMask {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // corner of cell (0,0,0)
  double voxel_size_m = 0.0;
  int64_t cells[3] = {0, 0, 0};
  std::vector<uint8_t> flags;  // cells[0]*cells[1]*cells[2], cell (x,y,z) at (x*cells[1] + y)*cells[2] + z
};
TriangleMesh extract_mesh(const SdfFunction& sdf, const Eigen::Vector3d& bounds_min,
                          const Eigen::Vector3d& bounds_max, const MarchingCubesConfig& config,
                          const CellMask* cells = nullptr);

// Same surface from a dense lattice already in memory.
// sdf: [nx,ny,nz] float32 indexed (x,y,z); valid: [nx,ny,nz] bool or undefined.
TriangleMesh extract_mesh_from_volume(const torch::Tensor& sdf, const torch::Tensor& valid,
                                      const Eigen::Vector3d& origin, double voxel_size_m,
                                      double iso = 0.0, bool compute_normals = true);

}  // namespace higs
