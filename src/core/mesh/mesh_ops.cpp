#include "core/mesh/mesh_ops.h"

#include <cstdio>
#include <string>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {

void require_finite_vertices(const TriangleMesh& mesh, const std::string& what) {
  if (!mesh.vertices.defined() || mesh.vertices.numel() == 0) return;
  const torch::Tensor ok = torch::isfinite(mesh.vertices).all(1);
  const int64_t bad = ok.numel() - ok.sum().item<int64_t>();
  if (bad == 0) return;
  const int64_t i = torch::logical_not(ok).nonzero()[0][0].item<int64_t>();
  const torch::Tensor v = mesh.vertices[i].to(torch::kFloat64).cpu();
  char xyz[96];
  std::snprintf(xyz, sizeof(xyz), "(%g, %g, %g)", v[0].item<double>(), v[1].item<double>(), v[2].item<double>());
  throw Error(what + ": vertex " + std::to_string(i) + " is not finite " + xyz + "; " + std::to_string(bad) +
              " of " + std::to_string(ok.numel()) + " vertices are");
}

void check_mesh(const TriangleMesh& mesh, const char* what) {
  const std::string w(what);
  TORCH_CHECK(mesh.vertices.defined(), w, ": vertices undefined");
  check_tensor(mesh.vertices, (w + ".vertices").c_str(), {-1, 3}, torch::kFloat32);
  const int64_t v = mesh.num_vertices();
  if (mesh.faces.defined()) {
    check_tensor(mesh.faces, (w + ".faces").c_str(), {-1, 3}, torch::kInt64);
    if (mesh.faces.numel() > 0) {
      const int64_t lo = mesh.faces.min().item<int64_t>();
      const int64_t hi = mesh.faces.max().item<int64_t>();
      TORCH_CHECK(lo >= 0 && hi < v, w, ": face index out of range [0,", v, "): min ", lo,
                  " max ", hi);
    }
  }
  if (mesh.colors.defined()) {
    check_tensor(mesh.colors, (w + ".colors").c_str(), {v, 3}, torch::kUInt8);
  }
  if (mesh.normals.defined()) {
    check_tensor(mesh.normals, (w + ".normals").c_str(), {v, 3}, torch::kFloat32);
  }
}

torch::Tensor face_area_normals(const TriangleMesh& mesh) {
  if (mesh.num_faces() == 0) return torch::zeros({0, 3}, torch::kFloat32);
  const auto& f = mesh.faces;
  const auto a = mesh.vertices.index_select(0, f.select(1, 0));
  const auto b = mesh.vertices.index_select(0, f.select(1, 1));
  const auto c = mesh.vertices.index_select(0, f.select(1, 2));
  return torch::cross(b - a, c - a, 1);
}

torch::Tensor face_areas(const TriangleMesh& mesh) {
  return 0.5 * face_area_normals(mesh).norm(2, 1);
}

torch::Tensor compute_vertex_normals(const TriangleMesh& mesh) {
  auto n = torch::zeros({mesh.num_vertices(), 3}, torch::kFloat32);
  if (mesh.num_faces() == 0) return n;
  // Summing the un-normalised face normals weights each face by its area.
  const auto fn = face_area_normals(mesh);
  for (int k = 0; k < 3; ++k) n.index_add_(0, mesh.faces.select(1, k), fn);
  const auto len = n.norm(2, 1, true);
  return torch::where(len > 0, n / len.clamp_min(1e-30), n);
}

}  // namespace higs
