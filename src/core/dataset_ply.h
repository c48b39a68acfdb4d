// The part of PLY the loaders need: vertex positions (+ optional intensity and
// colour) and triangle faces, from ASCII or binary (either byte order) files.
// Used for LiDAR scans (CloudCompare's "x y z scalar_intensity") and for
// reference meshes shipped with datasets (Replica's <scene>_mesh.ply).
#pragma once
#include <torch/torch.h>

#include <string>

#include "core/mesh.h"

namespace higs {

struct PlyData {
  torch::Tensor points;     // [N,3] float32
  torch::Tensor intensity;  // [N] float32, when a vertex property "intensity" /
                            // "scalar_intensity" / "reflectance" exists
  torch::Tensor colors;     // [N,3] uint8, when red/green/blue exist
  torch::Tensor faces;      // [F,3] int64, triangles (polygons are fanned)
};

// Throws higs::Error naming the file on a missing file, a malformed header,
// no x/y/z vertex properties, a truncated body or a face index out of range.
PlyData read_ply(const std::string& path, bool with_faces = true);

// mesh: vertices [V,3] float32, faces [F,3] int64 (may be empty: a point
// cloud), optional colors [V,3] uint8 -> binary little-endian PLY (written
// atomically). Used for the ground-truth mesh of dataset folders.
void write_ply(const std::string& path, const TriangleMesh& mesh);

// read_ply as a TriangleMesh (vertices, faces, colours when present).
TriangleMesh read_ply_mesh(const std::string& path);

}  // namespace higs
