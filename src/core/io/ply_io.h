// PLY meshes and point clouds (Turk 1994 format, as read by MeshLab, Open3D,
// Blender, CloudCompare).
//
// Written: `ply` / `format ascii 1.0 | binary_little_endian 1.0 |
// binary_big_endian 1.0` / `comment ...` / `element vertex N` with
// `property float x, y, z`, optional `property float nx, ny, nz`, optional
// `property uchar red, green, blue`, then (meshes only) `element face F` with
// `property list uchar int vertex_indices`, `end_header`. Files are written
// atomically (temporary file + rename).
//
// Read: ascii, binary_little_endian and binary_big_endian; scalar types
// char/uchar/short/ushort/int/uint/float/double (and the int8..float64
// aliases); x y z, nx ny nz, red green blue (uchar, or float in [0,1]);
// faces from the list `vertex_indices` (or `vertex_index`) with any integer
// count and index types, polygons split into triangle fans; every other
// property and element is skipped. A file without a face element is a point
// cloud. Errors name the file.
#pragma once
#include <torch/types.h>

#include <string>

#include "core/mesh/mesh.h"

namespace higs {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyWriteOptions {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  bool write_normals = true;  // when the mesh has normals
  bool write_colors = true;   // when the mesh has colours
  std::string comment = "written by HIGS";
};

// mesh: vertices [V,3] float32, faces [F,3] int64 (undefined = point cloud,
// no face element), colors [V,3] uint8 and normals [V,3] float32 optional.
void write_ply(const std::string& path, const TriangleMesh& mesh,
               const PlyWriteOptions& options = {});

// points: [N,3] float32; colors: [N,3] uint8 or undefined; normals: [N,3]
// float32 or undefined. Writes a PLY without faces.
void write_point_cloud_ply(const std::string& path, const torch::Tensor& points,
                           const torch::Tensor& colors = {}, const torch::Tensor& normals = {},
                           const PlyWriteOptions& options = {});

// Reads a PLY mesh or point cloud: vertices [V,3] float32, faces [F,3] int64
// ([0,3] for a point cloud), colors [V,3] uint8 and normals [V,3] float32
// when present (undefined otherwise). Throws higs::Error naming the file.
TriangleMesh read_ply(const std::string& path);

}  // namespace higs
