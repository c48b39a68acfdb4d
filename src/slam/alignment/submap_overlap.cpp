#include "slam/alignment/submap_overlap.h"

#include <ATen/CPUGeneratorImpl.h>
#include <Eigen/Geometry>
#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

struct OrientedBox {
  Eigen::Vector3d center;
  Eigen::Vector3d half;
  Eigen::Matrix3d axes;  // columns: the box axes in the world
};

OrientedBox oriented_box(const GridSpec& spec, const Eigen::Matrix4d& T_world) {
  OrientedBox b;
  const Eigen::Vector3d c = 0.5 * (spec.bounds_min + spec.bounds_max);
  b.center = T_world.topLeftCorner<3, 3>() * c + T_world.topRightCorner<3, 1>();
  b.half = 0.5 * (spec.bounds_max - spec.bounds_min);
  b.axes = T_world.topLeftCorner<3, 3>();
  return b;
}

// Projected radius of box b on axis n.
double box_radius(const OrientedBox& b, const Eigen::Vector3d& n) {
  double r = 0;
  for (int i = 0; i < 3; ++i) r += b.half[i] * std::abs(b.axes.col(i).dot(n));
  return r;
}

torch::Tensor bounds_tensor(const Eigen::Vector3d& v, double shift) {
  return torch::tensor({v.x() + shift, v.y() + shift, v.z() + shift}, torch::kFloat64);
}

}  // namespace

bool submap_boxes_intersect(const GridSpec& a, const Eigen::Matrix4d& T_world_a, const GridSpec& b,
                            const Eigen::Matrix4d& T_world_b) {
  const OrientedBox A = oriented_box(a, T_world_a), B = oriented_box(b, T_world_b);
  const Eigen::Vector3d d = B.center - A.center;
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) axes.push_back(A.axes.col(i));
  for (int i = 0; i < 3; ++i) axes.push_back(B.axes.col(i));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d n = A.axes.col(i).cross(B.axes.col(j));
      if (n.norm() > 1e-9) axes.push_back(n.normalized());  // parallel edges add no axis
    }
  }
  for (const auto& n : axes) {
    if (std::abs(d.dot(n)) > box_radius(A, n) + box_radius(B, n) + 1e-12) return false;
  }
  return true;
}

std::vector<SubmapPair> overlapping_pairs(const SdfMap& map,
                                          const std::vector<Eigen::Matrix4d>& T_world_submap) {
  if (T_world_submap.size() != map.submaps.size()) {
    throw Error("overlapping_pairs: " + std::to_string(T_world_submap.size()) + " poses for " +
                std::to_string(map.submaps.size()) + " submaps");
  }
  std::vector<SubmapPair> pairs;
  for (int u = 0; u < map.num_submaps(); ++u) {
    for (int v = 0; v < map.num_submaps(); ++v) {
      if (u == v) continue;
      if (submap_boxes_intersect(map.submaps[size_t(u)].field->grid()->spec(), T_world_submap[size_t(u)],
                                 map.submaps[size_t(v)].field->grid()->spec(), T_world_submap[size_t(v)])) {
        pairs.push_back({u, v});
      }
    }
  }
  return pairs;
}

torch::Tensor observed_by(const SdfSubmap& submap, const torch::Tensor& p_submap, double margin_m) {
  check_tensor(p_submap, "p_submap", {-1, 3});
  torch::NoGradGuard no_grad;
  const auto p = p_submap.detach().to(torch::kFloat64);
  const GridSpec& spec = submap.field->grid()->spec();
  auto in = (p >= bounds_tensor(spec.bounds_min, margin_m)).all(1).logical_and(
      (p <= bounds_tensor(spec.bounds_max, -margin_m)).all(1));
  if (!submap.observed) return in;
  // Observed when the whole cell is marked (trilinear value 1, sdf_map_io.h).
  return in.logical_and(submap.observed->query(p).squeeze(1) > 1.0 - 1e-4);
}

torch::Tensor observed_level_vertices(const SdfSubmap& submap, int level) {
  const GridSpec& spec = submap.field->grid()->spec();
  if (level < 0 || level >= spec.num_levels()) {
    throw Error("observed_level_vertices: level " + std::to_string(level) + " of a grid with " +
                std::to_string(spec.num_levels()) + " levels");
  }
  const auto res = spec.resolution(level);
  const double h = spec.levels[size_t(level)].voxel_size_m;
  std::vector<torch::Tensor> axis;
  for (int a = 0; a < 3; ++a) {
    axis.push_back(torch::arange(res[size_t(a)], torch::kFloat64) * h + spec.bounds_min[a]);
  }
  const auto g = torch::meshgrid(axis, "ij");
  const auto p = torch::stack({g[0].reshape(-1), g[1].reshape(-1), g[2].reshape(-1)}, 1);
  return p.index({observed_by(submap, p)});
}

torch::Tensor submap_surface_points(const SdfSubmap& submap, int64_t max_points, uint64_t seed) {
  const GridSpec& spec = submap.field->grid()->spec();
  const int fine = spec.num_levels() - 1;
  const double half_voxel = 0.5 * spec.levels[size_t(fine)].voxel_size_m;
  auto p = observed_level_vertices(submap, fine).to(torch::kFloat32).requires_grad_(true);
  auto& field = *submap.field.ptr();  // the decoder runs (non-const); nothing is changed
  const auto h = field.decoder()->forward(field.grid()->query(p));
  const auto grad = torch::autograd::grad({h.sum()}, {p})[0].detach();
  const auto hd = h.detach();
  // Newton step onto the zero level set along the gradient, kept only where
  // it is at most half a voxel: where the field is nearly flat, h / |grad h|
  // sends the point metres away (seen as PCL voxel-grid overflows in ICP).
  const auto gnorm = grad.norm(2, 1);
  const auto keep = (hd.abs() < half_voxel) & (hd.abs() <= half_voxel * gnorm) & (gnorm > 0);
  auto s = p.detach().index({keep}) -
           grad.index({keep}) * (hd.index({keep}) / gnorm.index({keep}).square()).unsqueeze(1);
  return subsample_rows(s, max_points, seed).to(torch::kFloat64);
}

torch::Tensor subsample_rows(const torch::Tensor& rows, int64_t max_rows, uint64_t seed) {
  if (max_rows <= 0 || rows.size(0) <= max_rows) return rows;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  return rows.index({torch::randperm(rows.size(0), gen, torch::kLong).slice(0, 0, max_rows)});
}

}  // namespace higs
