// Triangle mesh and point cloud containers (CPU tensors).
#pragma once
#include <torch/types.h>

namespace higs {

struct TriangleMesh {
  torch::Tensor vertices;  // [V,3] float32
  torch::Tensor faces;     // [F,3] int64, counter-clockwise seen from outside
  torch::Tensor colors;    // optional [V,3] uint8
  torch::Tensor normals;   // optional [V,3] float32

  int64_t num_vertices() const { return vertices.defined() ? vertices.size(0) : 0; }
  int64_t num_faces() const { return faces.defined() ? faces.size(0) : 0; }
};

}  // namespace higs
