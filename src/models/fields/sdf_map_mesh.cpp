#include "models/fields/sdf_map_mesh.h"

#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"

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

namespace {

// A map of several submaps: the lattice is axis-aligned in the world frame
// over the box around every submap, at the finest observed-grid spacing; a
// coarse vertex counts as observed when some submap observed it.
TriangleMesh extract_fused_mesh(const SdfMap& map, const MarchingCubesConfig& config, double band_m) {
  FusedSdfField fused = map.fused();
  const auto [lo, hi] = fused->world_bounds();
  double v = 0;
  for (const auto& s : map.submaps) {
    const double sv = s.observed ? s.observed->spec().levels[0].voxel_size_m
                                 : s.field->grid()->spec().levels.back().voxel_size_m;
    v = v == 0 ? sv : std::min(v, sv);
  }
  GridSpec world;
  world.bounds_min = lo;
  world.bounds_max = hi;
  world.levels = {LevelSpec{v, 1, false}};
  GridInitConfig zeros;
  zeros.type = "zeros";
  HierarchicalGrid observed(world, zeros);
  const auto r = world.resolution(0);
  const auto vertices = lattice_points(lo, v, r);
  std::vector<torch::Tensor> marks;
  for (int64_t i = 0; i < vertices.size(0); i += 1 << 18) {
    marks.push_back(fused->observed_any(vertices.slice(0, i, std::min<int64_t>(vertices.size(0), i + (1 << 18)))));
  }
  observed->set_level(0, torch::cat(marks).to(torch::kFloat32).reshape({-1, 1}));
  return extract_field_mesh([fused](const torch::Tensor& p) mutable { return fused->sdf_no_grad(p); }, world,
                            observed, config, band_m);
}

}  // namespace

TriangleMesh extract_sdf_map_mesh(const SdfMap& map, const MarchingCubesConfig& config, double band_m) {
  if (map.empty()) throw Error("extract_sdf_map_mesh: the map has no SDF field");
  torch::NoGradGuard no_grad;
  if (map.num_submaps() > 1) return extract_fused_mesh(map, config, band_m);
  SdfField field = map.submaps[0].field;  // the holder's non-const accessors; same module
  const HierarchicalGrid& map_observed = map.submaps[0].observed;
  const Eigen::Matrix4d& T = field->T_world_submap();
  if (T.isIdentity()) {
    return extract_field_mesh([field](const torch::Tensor& p) mutable { return field->sdf_no_grad(p); },
                              field->grid()->spec(), map_observed, config, band_m);
  }
  // The lattice lives in the submap frame (axis-aligned with the grid), so
  // the field is sampled at world points R p + t.
  const torch::Tensor R = to_tensor(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), torch::kFloat32);
  const torch::Tensor t =
      torch::tensor({T(0, 3), T(1, 3), T(2, 3)}, torch::kFloat64).to(torch::kFloat32);
  const PointFunction sdf_submap = [&](const torch::Tensor& p_submap) {
    return field->sdf_no_grad(torch::addmm(t, p_submap, R.t()));
  };
  TriangleMesh mesh = extract_field_mesh(sdf_submap, field->grid()->spec(), map_observed, config, band_m);
  if (mesh.num_vertices() > 0) {
    mesh.vertices = torch::addmm(t, mesh.vertices, R.t());
    if (mesh.normals.defined()) mesh.normals = torch::matmul(mesh.normals, R.t());
  }
  return mesh;
}

TriangleMesh extract_field_mesh(const PointFunction& sdf_fn, const GridSpec& spec,
                                const HierarchicalGrid& observed, const MarchingCubesConfig& config,
                                double band_m) {
  torch::NoGradGuard no_grad;
  GridSpec coarse;
  coarse.bounds_min = spec.bounds_min;
  coarse.bounds_max = spec.bounds_max;
  coarse.levels = {observed ? observed->spec().levels[0] : LevelSpec{spec.levels.back().voxel_size_m, 1, false}};
  const double v = coarse.levels[0].voxel_size_m;
  const auto r = coarse.resolution(0);
  const double band = band_m > 0 ? band_m : 2.0 * v;

  // Coarse decode, then per-cell flags [X-1,Y-1,Z-1] via 2x2x2 pooling.
  const auto sdf = sdf_fn(lattice_points(coarse.bounds_min, v, r)).reshape({1, 1, r[0], r[1], r[2]});
  const auto near = ((sdf - config.iso).abs() < band).to(torch::kFloat32);
  // Not dilated: a cell that holds surface has a corner within half its
  // diagonal (0.87 voxel) of it, so the default band of two voxels keeps it
  // for fields up to ~2.3 m per m steep. (A one-cell dilation, as this mesher
  // had before, gave the identical mesh of the demo room at 1.3x the time.)
  const auto cell_near = torch::max_pool3d(near, {2, 2, 2}, {1, 1, 1});
  torch::Tensor cell_obs = torch::ones_like(cell_near);
  if (observed) {
    const auto obs = observed->level_features(0).detach().reshape({1, 1, r[0], r[1], r[2]});
    cell_obs = -torch::max_pool3d(-(obs > 0.5).to(torch::kFloat32), {2, 2, 2}, {1, 1, 1});
  }
  const auto candidate = (cell_near > 0.5).logical_and(cell_obs > 0.5).reshape({-1}).to(torch::kUInt8).contiguous();
  CellMask mask;
  mask.origin = spec.bounds_min;
  mask.voxel_size_m = v;
  for (int a = 0; a < 3; ++a) mask.cells[a] = r[size_t(a)] - 1;
  mask.flags.assign(candidate.data_ptr<uint8_t>(), candidate.data_ptr<uint8_t>() + candidate.numel());
  const SdfFunction fn = [&](const torch::Tensor& points) { return SdfBatch{sdf_fn(points), torch::Tensor()}; };
  return extract_mesh(fn, spec.bounds_min, spec.bounds_max, config, &mask);
}

}  // namespace higs
