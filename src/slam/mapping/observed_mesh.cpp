#include "slam/mapping/observed_mesh.h"

#include "core/mesh/marching_cubes.h"

namespace higs {
namespace {

// Vertex positions of a lattice [X*Y*Z, 3] (x slowest), float32.
torch::Tensor lattice_points(const Eigen::Vector3d& origin, double v, const std::array<int64_t, 3>& r) {
  const auto f = torch::TensorOptions().dtype(torch::kFloat32);
  auto gx = torch::arange(r[0], f) * float(v) + float(origin.x());
  auto gy = torch::arange(r[1], f) * float(v) + float(origin.y());
  auto gz = torch::arange(r[2], f) * float(v) + float(origin.z());
  auto g = torch::meshgrid({gx, gy, gz}, "ij");
  return torch::stack({g[0], g[1], g[2]}, 3).reshape({-1, 3});
}

}  // namespace

TriangleMesh extract_observed_mesh(const SdfMap& map, const ObservedMeshConfig& config) {
  SdfField field = map.field;  // non-const holder for the non-const accessors
  return extract_observed_mesh([field](const torch::Tensor& p) mutable { return field->sdf_no_grad(p); },
                               field->grid()->spec(), map.observed, config);
}

TriangleMesh extract_observed_mesh(const SdfQuery& sdf_fn, const GridSpec& spec,
                                   const HierarchicalGrid& observed, const ObservedMeshConfig& config) {
  torch::NoGradGuard no_grad;
  GridSpec coarse;
  coarse.bounds_min = spec.bounds_min;
  coarse.bounds_max = spec.bounds_max;
  coarse.levels = {observed ? observed->spec().levels[0] : LevelSpec{spec.levels.back().voxel_size_m, 1, false}};
  const double v = coarse.levels[0].voxel_size_m;
  const auto r = coarse.resolution(0);
  const double band = config.band_m > 0 ? config.band_m : 2.0 * v;

  // Coarse decode, then per-cell flags [X-1,Y-1,Z-1] via 2x2x2 pooling.
  const auto sdf = sdf_fn(lattice_points(coarse.bounds_min, v, r)).reshape({1, 1, r[0], r[1], r[2]});
  const auto near = (sdf.abs() < band).to(torch::kFloat32);
  auto cell_near = torch::max_pool3d(near, {2, 2, 2}, {1, 1, 1});
  cell_near = torch::max_pool3d(cell_near, {3, 3, 3}, {1, 1, 1}, {1, 1, 1});  // one-cell dilation
  torch::Tensor cell_obs = torch::ones_like(cell_near);
  if (observed) {
    const auto obs = observed->level_features(0).detach().reshape({1, 1, r[0], r[1], r[2]});
    cell_obs = -torch::max_pool3d(-(obs > 0.5).to(torch::kFloat32), {2, 2, 2}, {1, 1, 1});
  }
  const auto candidate = (cell_near > 0.5).logical_and(cell_obs > 0.5).reshape({-1}).contiguous();
  const std::array<int64_t, 3> cells{r[0] - 1, r[1] - 1, r[2] - 1};
  const auto origin = torch::tensor({float(spec.bounds_min.x()), float(spec.bounds_min.y()),
                                     float(spec.bounds_min.z())});
  const auto last = torch::tensor({cells[0] - 1, cells[1] - 1, cells[2] - 1}, torch::kInt64);

  const SdfFunction fn = [&](const torch::Tensor& points) {
    auto c = ((points - origin) / float(v)).floor().to(torch::kInt64);
    const auto inside = (c >= 0).all(1).logical_and((c <= last + 1).all(1));
    c = torch::minimum(c.clamp_min(0), last);
    const auto idx = c.select(1, 0) * (cells[1] * cells[2]) + c.select(1, 1) * cells[2] + c.select(1, 2);
    const auto valid = candidate.index_select(0, idx).logical_and(inside);
    SdfBatch b;
    b.sdf = torch::ones({points.size(0)}, torch::kFloat32);
    const auto sel = valid.nonzero().squeeze(1);
    if (sel.size(0) > 0) b.sdf.index_put_({sel}, sdf_fn(points.index_select(0, sel)));
    b.valid = valid;
    return b;
  };
  MarchingCubesConfig mc;
  mc.voxel_size_m = config.voxel_size_m;
  return extract_mesh(fn, spec.bounds_min, spec.bounds_max, mc);
}

}  // namespace higs
