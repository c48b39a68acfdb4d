// Mesh fixtures shared by the tests.
#pragma once
#include <torch/types.h>

#include "core/mesh/mesh.h"

namespace higs::test {

// Unit cube [0,1]^3, 12 triangles, counter-clockwise seen from outside.
inline TriangleMesh unit_cube() {
  TriangleMesh m;
  m.vertices = torch::tensor({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,  //
                              0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1},
                             torch::kFloat32)
                   .view({8, 3});
  m.faces = torch::tensor({0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                           1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7},
                          torch::kInt64)
                .view({12, 3});
  return m;
}

}  // namespace higs::test
