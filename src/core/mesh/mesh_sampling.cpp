#include "core/mesh/mesh_sampling.h"

#include <ATen/CPUGeneratorImpl.h>

#include "core/base/error.h"
#include "core/mesh/mesh_ops.h"

namespace higs {

SurfaceSamples sample_surface(const TriangleMesh& mesh, int64_t num_points, uint64_t seed) {
  check_mesh(mesh, "sample_surface mesh");
  require_finite_vertices(mesh, "sample_surface mesh");
  TORCH_CHECK(num_points >= 0, "sample_surface: num_points must be >= 0, got ", num_points);
  SurfaceSamples out;
  const auto vertices = mesh.vertices.cpu().to(torch::kFloat64);
  const auto faces = mesh.faces.defined() ? mesh.faces.cpu() : torch::zeros({0, 3}, torch::kInt64);
  const auto a = vertices.index_select(0, faces.select(1, 0));
  const auto b = vertices.index_select(0, faces.select(1, 1));
  const auto c = vertices.index_select(0, faces.select(1, 2));
  const auto area = 0.5 * torch::cross(b - a, c - a, 1).norm(2, 1);
  const auto cdf = area.cumsum(0);
  const double total = cdf.numel() > 0 ? cdf[-1].item<double>() : 0.0;
  if (!(total > 0)) {
    throw Error("sample_surface: mesh has no surface area (" + std::to_string(mesh.num_faces()) +
                " faces)");
  }
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  // Face by inverse CDF of the areas: face i is hit when cdf[i-1] <= u < cdf[i],
  // so zero-area faces are never chosen.
  const auto u = torch::rand({num_points}, gen, torch::kFloat64) * total;
  out.face_ids = torch::searchsorted(cdf, u, /*out_int32=*/false, /*right=*/true)
                     .clamp_max(faces.size(0) - 1);
  // Uniform point in a triangle (Osada et al. 2002, Sec. 4.2):
  // (1 - sqrt(r1)) A + sqrt(r1) (1 - r2) B + sqrt(r1) r2 C.
  const auto r = torch::rand({num_points, 2}, gen, torch::kFloat64);
  const auto s1 = r.select(1, 0).sqrt().unsqueeze(1);
  const auto r2 = r.select(1, 1).unsqueeze(1);
  const auto& f = out.face_ids;
  out.points = ((1 - s1) * a.index_select(0, f) + s1 * (1 - r2) * b.index_select(0, f) +
                s1 * r2 * c.index_select(0, f))
                   .to(torch::kFloat32);
  return out;
}

}  // namespace higs
