// Small geometric helpers on TriangleMesh shared by meshing, sampling and IO.
#pragma once
#include <torch/types.h>

#include <string>

#include "core/mesh/mesh.h"

namespace higs {

// Checks the TriangleMesh contract (shapes, dtypes, face indices in range);
// `what` names the mesh in the error.
void check_mesh(const TriangleMesh& mesh, const char* what);

// Throws higs::Error "<what>: vertex I is not finite (x, y, z); K of N
// vertices are" when a vertex holds NaN or inf (the k-d trees and samplers
// downstream would abort or answer garbage).
void require_finite_vertices(const TriangleMesh& mesh, const std::string& what);

// Face normals scaled by twice the face area: [F,3] float32
// ((b - a) x (c - a) for face (a, b, c)).
torch::Tensor face_area_normals(const TriangleMesh& mesh);

// Face areas: [F] float32.
torch::Tensor face_areas(const TriangleMesh& mesh);

// Area-weighted unit vertex normals: [V,3] float32 (zero for vertices that
// touch no face of non-zero area).
torch::Tensor compute_vertex_normals(const TriangleMesh& mesh);

}  // namespace higs
