// Submaps cut from one analytic world field, for the alignment tests: every
// level of every submap stores, at each of its vertices z, the world
// features g(T_world_submap z) (the room's SDF and three smooth waves), so
// two submaps agree wherever they overlap exactly when their poses are the
// true ones; the passthrough decoder reads the fine SDF feature.
#pragma once
#include <torch/types.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/data/synth_dataset.h"
#include "core/geometry/eigen_bridge.h"
#include "core/geometry/lie.h"
#include "core/synth/sdf.h"
#include "models/fields/sdf_map_io.h"
#include "support/sdf_fixtures.h"

namespace higs::test {

// g(p): [N,3] world -> [N,4]: clamped room SDF, and waves that break the
// room's symmetries (the test is about the solver, not about ambiguity).
inline torch::Tensor world_features(const synth::IndoorScene& scene, const torch::Tensor& p) {
  const auto x = p.select(1, 0), y = p.select(1, 1), z = p.select(1, 2);
  return torch::stack({synth::scene_sdf(scene, p.to(torch::kFloat32)).to(p.dtype()).clamp(-1.9, 1.9),
                       0.3 * torch::sin(1.3 * x + 0.7 * y + 0.2 * z),
                       0.3 * torch::cos(0.9 * y - 0.5 * z + 0.3 * x),
                       0.3 * torch::sin(0.8 * z + 1.1 * x - 0.4 * y)},
                      1);
}

// A default-level submap over `spec` at T_world_submap holding g.
inline SdfSubmap analytic_submap(const synth::IndoorScene& scene, const GridSpec& spec,
                                 const Eigen::Matrix4d& T_world_submap, SdfDecoder decoder,
                                 torch::Dtype dtype = torch::kFloat32) {
  GridInitConfig zeros;
  zeros.type = "zeros";
  HierarchicalGrid grid(spec, zeros, dtype);
  const auto T = to_tensor(T_world_submap);
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    const double h = spec.levels[size_t(l)].voxel_size_m;
    const auto o = torch::TensorOptions().dtype(torch::kFloat64);
    const auto g = torch::meshgrid({torch::arange(r[0], o) * h + spec.bounds_min.x(),
                                    torch::arange(r[1], o) * h + spec.bounds_min.y(),
                                    torch::arange(r[2], o) * h + spec.bounds_min.z()},
                                   "ij");
    const auto z = torch::stack({g[0], g[1], g[2]}, 3).reshape({-1, 3});
    grid->set_level(l, world_features(scene, transform_points(T, z)));
  }
  return {SdfField(grid, decoder, T_world_submap), HierarchicalGrid(nullptr)};
}

// T * Exp(rotation about a tilted axis by rot_deg, translation of trans_m
// along a fixed direction): the perturbations of the tests.
inline Eigen::Matrix4d perturbed(const Eigen::Matrix4d& T, double rot_deg, double trans_m) {
  Eigen::Matrix4d D = Eigen::Matrix4d::Identity();
  D.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(rot_deg * M_PI / 180.0, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  D.topRightCorner<3, 1>() = trans_m * Eigen::Vector3d(0.6, 0.7, -0.4).normalized();
  return T * D;
}

}  // namespace higs::test
