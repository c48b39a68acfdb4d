// Small SDF maps for the models and CLI tests: a random map (random grid
// features and a freshly initialised decoder, fixed seed) and an analytic
// sphere map whose decoder passes one fine-level feature through unchanged,
// so h(x) is the trilinear interpolation of the exact sphere SDF.
#pragma once
#include <torch/types.h>

#include <Eigen/Geometry>
#include <functional>

#include "core/base/point_function.h"
#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_field.h"
#include "models/fields/sdf_map_io.h"

namespace higs::test {

// A rigid transform: rotation about a tilted axis and a translation.
inline Eigen::Matrix4d tilted_pose() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.7, -0.2, 0.35);
  return T;
}

// Bounds that are no multiple of the voxel sizes, so the last cells overhang.
inline GridSpec odd_spec(bool sparse_fine) {
  GridSpec spec = GridSpec::default_sdf({-1.03, -0.62, -0.41}, {0.97, 0.88, 0.66});
  spec.levels[1].sparse = sparse_fine;
  return spec;
}

// Random features (std 0.2) on every level; sparse levels get rows around a
// few random points so some cells have features and others do not.
inline SdfMap random_map(bool sparse_fine, const Eigen::Matrix4d& T_world_submap, uint64_t seed,
                         SdfDecoderConfig decoder_config = {}) {
  torch::manual_seed(seed);
  const GridSpec spec = odd_spec(sparse_fine);
  GridInitConfig init;
  init.std = 0.2;
  init.grow_std = 0.2;
  HierarchicalGrid grid(spec, init);
  if (sparse_fine) {
    const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()});
    const auto hi = torch::tensor({spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()});
    const auto seeds = (lo + torch::rand({12, 3}, torch::kFloat64) * (hi - lo)).to(torch::kFloat32);
    grid->allocate_near(seeds, 0.25);
  }
  decoder_config.input_dim = static_cast<int>(spec.total_feature_dim());
  SdfDecoder decoder(decoder_config);
  return SdfMap::single(SdfField(grid, decoder, T_world_submap), HierarchicalGrid(nullptr),
                       {{"scene", "random"}, {"seed", seed}});
}

// Points in and around the grid (world frame): uniform in the bounds grown by
// 0.1 m on every side (so some fall outside), plus lattice vertices of both
// levels and the two bound corners.
inline torch::Tensor probe_points(SdfMap map, int64_t n, uint64_t seed) {
  torch::manual_seed(seed);
  const GridSpec& spec = map.field()->grid()->spec();
  const Eigen::Vector3d lo = spec.bounds_min.array() - 0.1, hi = spec.bounds_max.array() + 0.1;
  auto lo_t = torch::tensor({lo.x(), lo.y(), lo.z()}), hi_t = torch::tensor({hi.x(), hi.y(), hi.z()});
  std::vector<torch::Tensor> parts{lo_t + torch::rand({n, 3}, torch::kFloat64) * (hi_t - lo_t)};
  std::vector<double> extra;
  for (int l = 0; l < spec.num_levels(); ++l) {
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d v = spec.vertex_position(l, i, (2 * i) % 5, (3 * i) % 4);
      extra.insert(extra.end(), {v.x(), v.y(), v.z()});
    }
  }
  for (const auto& v : {spec.bounds_min, spec.bounds_max}) extra.insert(extra.end(), {v.x(), v.y(), v.z()});
  parts.push_back(torch::tensor(extra, torch::kFloat64).reshape({-1, 3}));
  // Submap-frame points into the world frame (double, then float).
  auto p = torch::cat(parts);
  const Eigen::Matrix4d& T = map.field()->T_world_submap();
  auto R = torch::empty({3, 3}, torch::kFloat64), t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  return torch::addmm(t, p, R.t()).to(torch::kFloat32);
}

// The default decoder (8 -> 64 -> 1) made to read the fine level's first
// feature: h = relu(f_fine0 + 2) - 2 = f_fine0 for f_fine0 > -2.
inline SdfDecoder passthrough_decoder() {
  SdfDecoder decoder(SdfDecoderConfig{});
  torch::NoGradGuard no_grad;
  auto& layers = decoder->layers();
  for (auto& p : decoder->parameters()) p.zero_();
  layers[0]->weight[0][4] = 1.0;  // column 4 = fine level, feature 0
  layers[0]->bias[0] = 2.0;
  layers[1]->weight[0][0] = 1.0;
  layers[1]->bias[0] = -2.0;
  return decoder;
}

// A default SDF grid over `spec` whose fine level's first feature holds
// sdf(vertex) (clamped to [-1.9, 1.9]), read by passthrough_decoder(): the
// field is the trilinear interpolation of `sdf` at 0.1 m.
inline HierarchicalGrid lattice_sdf_grid(const GridSpec& spec, const PointFunction& sdf) {
  GridInitConfig init;
  init.type = "zeros";
  HierarchicalGrid grid(spec, init);
  const auto r = spec.resolution(1);
  const auto f = torch::TensorOptions().dtype(torch::kFloat64);
  auto g = torch::meshgrid({torch::arange(r[0], f) * spec.levels[1].voxel_size_m + spec.bounds_min.x(),
                            torch::arange(r[1], f) * spec.levels[1].voxel_size_m + spec.bounds_min.y(),
                            torch::arange(r[2], f) * spec.levels[1].voxel_size_m + spec.bounds_min.z()},
                           "ij");
  const auto vertices = torch::stack({g[0], g[1], g[2]}, 3).reshape({-1, 3}).to(torch::kFloat32);
  auto fine = torch::zeros({spec.num_vertices(1), 4});
  fine.select(1, 0).copy_(sdf(vertices).clamp(-1.9, 1.9));
  grid->set_level(1, fine);
  return grid;
}

struct Sphere {
  Eigen::Vector3d center{0.05, -0.03, 0.02};
  double radius = 0.5;
};

// An observed grid over the bounds of `spec` at 0.1 m: 1 at the vertices
// where `marked(position)` holds, else 0.
inline HierarchicalGrid observed_where(const GridSpec& spec, const std::function<bool(const Eigen::Vector3d&)>& marked) {
  GridSpec o = spec;
  o.levels = {{0.1, 1, false}};
  GridInitConfig zeros;
  zeros.type = "zeros";
  HierarchicalGrid observed(o, zeros);
  const auto r = o.resolution(0);
  auto v = torch::zeros({o.num_vertices(0), 1});
  auto va = v.accessor<float, 2>();
  for (int64_t i = 0; i < r[0]; ++i)
    for (int64_t j = 0; j < r[1]; ++j)
      for (int64_t k = 0; k < r[2]; ++k)
        if (marked(o.vertex_position(0, i, j, k))) va[(i * r[1] + j) * r[2] + k][0] = 1.0f;
  observed->set_level(0, v);
  return observed;
}

// A map over [-1,1]^3 (identity pose) whose field is the sphere SDF
// interpolated from the fine (0.1 m) vertices: the decoder is
// h = relu(f_fine0 + 2) - 2 = f_fine0 (|sphere SDF| < 2 inside the bounds).
// observed_max_x < 1 adds an observed grid covering x <= observed_max_x.
inline SdfMap sphere_map(const Sphere& s = {}, double observed_max_x = 2.0) {
  const GridSpec spec = GridSpec::default_sdf({-1, -1, -1}, {1, 1, 1});
  GridInitConfig init;
  init.type = "zeros";
  HierarchicalGrid grid(spec, init);
  const auto r = spec.resolution(1);
  auto fine = torch::zeros({spec.num_vertices(1), 4});
  auto acc = fine.accessor<float, 2>();
  for (int64_t i = 0; i < r[0]; ++i)
    for (int64_t j = 0; j < r[1]; ++j)
      for (int64_t k = 0; k < r[2]; ++k)
        acc[(i * r[1] + j) * r[2] + k][0] =
            float((spec.vertex_position(1, i, j, k) - s.center).norm() - s.radius);
  grid->set_level(1, fine);

  SdfMap map = SdfMap::single(SdfField(grid, passthrough_decoder()), HierarchicalGrid(nullptr), {{"scene", "sphere"}});
  if (observed_max_x < 1.0) {
    map.submaps[0].observed =
        observed_where(spec, [observed_max_x](const Eigen::Vector3d& v) { return v.x() <= observed_max_x + 1e-9; });
  }
  return map;
}

}  // namespace higs::test
