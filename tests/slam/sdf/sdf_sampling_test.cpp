// Ray sampling on a synthetic plane: shapes, sample kinds, depth ranges and
// the "ray" bound b = (D - z) |dir|.
#include <gtest/gtest.h>

#include "core/sensor/camera.h"
#include "core/sensor/frame.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs {
namespace {

// A camera looking down +z at a fronto-parallel plane at depth_m, translated by t.
Frame plane_frame(double depth_m, const Eigen::Vector3d& t, int64_t index = 0) {
  Frame f;
  f.index = index;
  f.camera = PinholeCamera::from_fov(16, 12, 60.0);
  f.depth = torch::full({12, 16}, static_cast<float>(depth_m));
  f.depth.index_put_({0, 0}, 0.0f);  // one invalid pixel
  f.T_world_sensor.block<3, 1>(0, 3) = t;
  return f;
}

TEST(SdfSampling, ShapesKindsAndBoundsOnAPlane) {
  SdfSamplingConfig c;
  RayBank bank(c.min_depth_m, c.max_depth_m);
  bank.add_frame(plane_frame(2.0, {1, 2, 3}, 0));
  bank.add_frame(plane_frame(3.0, {0, 0, 0}, 1));
  EXPECT_EQ(bank.num_rays(), 2 * (16 * 12 - 1));

  const auto s = sample_sdf_rays(bank, torch::tensor({0, 1}, torch::kInt64), c);
  const int P = c.samples_per_ray();
  ASSERT_EQ(P, 27);
  const int64_t M = 2 * 200 * P;
  ASSERT_EQ(s.num_rays, 400);
  ASSERT_EQ(s.points.sizes(), (std::vector<int64_t>{M, 3}));
  ASSERT_EQ(s.bound.sizes(), (std::vector<int64_t>{M}));
  ASSERT_EQ(s.kind.sizes(), (std::vector<int64_t>{M}));
  ASSERT_EQ(s.frame.sizes(), (std::vector<int64_t>{M}));

  const auto kind = s.kind.reshape({-1, P});
  EXPECT_TRUE((kind.select(1, 0) == int8_t(SdfSampleKind::kSurface)).all().item<bool>());
  EXPECT_TRUE((kind.slice(1, 1, 8) == int8_t(SdfSampleKind::kNearSurface)).all().item<bool>());
  EXPECT_TRUE((kind.slice(1, 8) == int8_t(SdfSampleKind::kStratified)).all().item<bool>());

  // Camera-frame z of every sample (R = I): world minus the frame's translation.
  const auto frame = s.frame;
  const auto tz = torch::where(frame == 0, torch::full_like(s.bound, 3.0), torch::zeros_like(s.bound));
  const auto z = s.points.select(1, 2) - tz;
  const auto D = torch::where(frame == 0, torch::full_like(z, 2.0), torch::full_like(z, 3.0));
  EXPECT_GE(z.min().item<double>(), c.min_depth_m - 1e-5);
  EXPECT_LE((z - D).max().item<double>(), c.dist_behind_surface_m + 1e-5);

  // Surface samples lie on the plane with b = 0.
  const auto surf = s.kind == int8_t(SdfSampleKind::kSurface);
  EXPECT_LT((z.masked_select(surf) - D.masked_select(surf)).abs().max().item<double>(), 1e-5);
  EXPECT_LT(s.bound.masked_select(surf).abs().max().item<double>(), 1e-6);

  // b = (D - z) |dir| with dir = (x/z, y/z, 1) of the sample itself.
  const auto tx = torch::where(frame == 0, torch::full_like(z, 1.0), torch::zeros_like(z));
  const auto ty = torch::where(frame == 0, torch::full_like(z, 2.0), torch::zeros_like(z));
  const auto dx = (s.points.select(1, 0) - tx) / z;
  const auto dy = (s.points.select(1, 1) - ty) / z;
  const auto norm = (dx * dx + dy * dy + 1).sqrt();
  EXPECT_LT((s.bound - (D - z) * norm).abs().max().item<double>(), 1e-4);

  // One stratified sample per bin of [min_depth, D + 0.1].
  const auto zs = z.reshape({-1, P}).slice(1, 8);
  const auto Dr = D.reshape({-1, P}).select(1, 0).unsqueeze(1);
  const auto len = (Dr + c.dist_behind_surface_m - c.min_depth_m) / 19.0;
  const auto bin = torch::arange(19, torch::kFloat32).unsqueeze(0);
  EXPECT_TRUE((zs >= c.min_depth_m + bin * len - 1e-4).all().item<bool>());
  EXPECT_TRUE((zs <= c.min_depth_m + (bin + 1) * len + 1e-4).all().item<bool>());
}

TEST(SdfSampling, FramesWithoutDepthAreSkipped) {
  SdfSamplingConfig c;
  c.rays_per_frame = 10;
  RayBank bank(c.min_depth_m, c.max_depth_m);
  Frame empty = plane_frame(2.0, {0, 0, 0}, 0);
  empty.depth.zero_();
  bank.add_frame(empty);
  bank.add_frame(plane_frame(2.0, {0, 0, 0}, 1));
  EXPECT_EQ(bank.frames_with_rays().size(0), 1);
  const auto s = sample_sdf_rays(bank, torch::tensor({0, 1}, torch::kInt64), c);
  EXPECT_EQ(s.num_rays, 10);
  EXPECT_TRUE((s.frame == 1).all().item<bool>());
}

TEST(SdfSampling, LidarRaysUseRange) {
  SdfSamplingConfig c;
  RayBank bank(c.min_depth_m, c.max_depth_m);
  Frame f;
  f.sensor = SensorKind::kLidar;
  f.points = torch::tensor({{3.0f, 0.0f, 0.0f}, {0.0f, -4.0f, 0.0f}, {0.0f, 0.0f, 0.01f}});
  f.T_world_sensor.block<3, 1>(0, 3) = Eigen::Vector3d(0, 0, 1);
  bank.add_frame(f);
  EXPECT_EQ(bank.num_rays(), 2);  // the 1 cm point is below min_depth
  const auto s = sample_sdf_rays(bank, torch::tensor({0}, torch::kInt64), c);
  const auto rel = s.points - torch::tensor({0.0f, 0.0f, 1.0f});
  const auto dist = rel.norm(2, 1);
  // Range minus distance from the sensor, per sample (range 3 or 4 by axis).
  const auto range = torch::where(rel.select(1, 0).abs() > rel.select(1, 1).abs(),
                                  torch::full_like(dist, 3.0), torch::full_like(dist, 4.0));
  EXPECT_LT((s.bound - (range - dist)).abs().max().item<double>(), 1e-4);
  EXPECT_LT(rel.select(1, 2).abs().max().item<double>(), 1e-5);  // rays stay horizontal
}

TEST(SdfSampling, SurfacePointsAreInTheWorldFrame) {
  RayBank bank(0.07, 12.0);
  bank.add_frame(plane_frame(2.0, {1, 2, 3}));
  const auto p = bank.surface_points(50, 0);
  EXPECT_EQ(p.size(0), 50);
  EXPECT_LT((p.select(1, 2) - 5.0).abs().max().item<double>(), 1e-5);
}

}  // namespace
}  // namespace higs
