// Ray sampling on a synthetic plane: shapes, sample kinds, depth ranges and
// the "ray" bound b = (D - z) |dir|.
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <utility>
#include <vector>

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

// The sampler as batched tensor ops (the implementation before the one-pass
// loop): same random draws in the same order, so the same samples (bounds to
// the last bit of |dir|).
SdfSamples reference_samples(const RayBank& bank, const torch::Tensor& frames_in,
                             const SdfSamplingConfig& c, at::Generator gen) {
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  SdfSamples out;
  out.samples_per_ray = c.samples_per_ray();
  // Frames without a valid ray cannot be sampled.
  const auto counts_all = bank.frame_count().index_select(0, frames_in);
  const auto frames = frames_in.index_select(0, (counts_all > 0).nonzero().squeeze(1));
  const int64_t n = c.rays_per_frame;
  const int64_t rays = frames.size(0) * n;
  out.num_rays = rays;

  // Ray choice, uniform over each frame's valid rays (with replacement).
  const auto ray_frame = frames.repeat_interleave(n);                      // [Rb]
  const auto count = bank.frame_count().index_select(0, ray_frame);        // [Rb]
  const auto offset = bank.frame_offset().index_select(0, ray_frame);      // [Rb]
  auto u = at::rand({rays}, gen, torch::TensorOptions().dtype(torch::kFloat64));
  auto pick = (u * count.to(torch::kFloat64)).to(torch::kInt64);
  pick = torch::minimum(pick, count - 1) + offset;
  const auto dir = bank.dirs().index_select(0, pick);   // [Rb,3]
  const auto D = bank.depth().index_select(0, pick);    // [Rb]
  const auto lo = static_cast<float>(c.min_depth_m);
  const auto far = (D + static_cast<float>(c.dist_behind_surface_m)).unsqueeze(1);  // [Rb,1]

  // Depths along the ray: surface, near-surface, stratified.
  std::vector<torch::Tensor> z_parts;
  if (c.surface_samples > 0) {
    z_parts.push_back(D.unsqueeze(1));
    if (c.surface_samples > 1) {
      auto z = D.unsqueeze(1) + static_cast<float>(c.surface_sigma_m) *
                                    at::randn({rays, c.surface_samples - 1}, gen, f32);
      z_parts.push_back(torch::minimum(z.clamp_min(lo), far));
    }
  }
  if (c.stratified_samples > 0) {
    const auto bins = torch::arange(c.stratified_samples, f32).unsqueeze(0);  // [1,S]
    const auto jitter = at::rand({rays, c.stratified_samples}, gen, f32);
    z_parts.push_back(lo + (far - lo) * (bins + jitter) / static_cast<float>(c.stratified_samples));
  }
  const auto z = torch::cat(z_parts, 1);  // [Rb,P]
  const int64_t P = z.size(1);

  // World points: R_world_sensor (z * dir) + t_world_sensor, batched over rays.
  const auto R = bank.R_world_sensor().index_select(0, ray_frame);  // [Rb,3,3]
  const auto t = bank.t_world_sensor().index_select(0, ray_frame);  // [Rb,3]
  const auto Rd = torch::bmm(R, dir.unsqueeze(2)).squeeze(2);       // [Rb,3] world direction
  out.points = (t.unsqueeze(1) + Rd.unsqueeze(1) * z.unsqueeze(2)).reshape({-1, 3});
  out.bound = ((D.unsqueeze(1) - z) * dir.norm(2, 1, true)).reshape({-1});

  std::vector<int64_t> kinds;
  for (int i = 0; i < c.surface_samples; ++i) {
    kinds.push_back(static_cast<int64_t>(i == 0 ? SdfSampleKind::kSurface : SdfSampleKind::kNearSurface));
  }
  for (int i = 0; i < c.stratified_samples; ++i) {
    kinds.push_back(static_cast<int64_t>(SdfSampleKind::kStratified));
  }
  out.kind = torch::tensor(kinds, torch::kInt64).to(torch::kInt8).repeat({rays});
  out.frame = ray_frame.repeat_interleave(P);
  return out;
}

// A rotated, translated frame at a tilted plane: rays of every direction.
Frame tilted_frame(int64_t index) {
  Frame f = plane_frame(1.5 + 0.3 * index, {0.2 * index, -0.1, 0.4}, index);
  f.depth = f.depth + 0.2f * torch::rand({12, 16});
  const Eigen::AngleAxisd rot(0.3 + 0.5 * index, Eigen::Vector3d(1, 2, 3).normalized());
  f.T_world_sensor.block<3, 3>(0, 0) = rot.toRotationMatrix();
  return f;
}

TEST(SdfSampling, OnePassMatchesTheTensorOpReference) {
  torch::manual_seed(3);
  RayBank bank(0.07, 12.0);
  for (int64_t i = 0; i < 4; ++i) bank.add_frame(tilted_frame(i));
  const auto frames = torch::tensor({2, 0, 3, 3}, torch::kInt64);
  const int threads_before = at::get_num_threads();
  for (const auto& [near, strat] : std::vector<std::pair<int, int>>{{8, 19}, {1, 0}, {0, 5}, {3, 2}}) {
    at::set_num_threads(near == 8 ? 2 : 1);  // parallel and serial
    SdfSamplingConfig c;
    c.rays_per_frame = 700;
    c.surface_samples = near;
    c.stratified_samples = strat;
    const SdfSamples fast = sample_sdf_rays(bank, frames, c, at::make_generator<at::CPUGeneratorImpl>(11));
    const SdfSamples ref = reference_samples(bank, frames, c, at::make_generator<at::CPUGeneratorImpl>(11));
    SCOPED_TRACE("surface_samples " + std::to_string(near) + ", stratified " + std::to_string(strat));
    EXPECT_EQ(fast.num_rays, ref.num_rays);
    EXPECT_EQ(fast.samples_per_ray, ref.samples_per_ray);
    EXPECT_TRUE(torch::equal(fast.kind, ref.kind));
    EXPECT_TRUE(torch::equal(fast.frame, ref.frame));
    EXPECT_TRUE(torch::equal(fast.points, ref.points)) << (fast.points - ref.points).abs().max().item<float>();
    // |dir| may differ in the last bit (LibTorch's norm fuses multiply-adds).
    EXPECT_TRUE(torch::allclose(fast.bound, ref.bound, 1e-6, 1e-7))
        << (fast.bound - ref.bound).abs().max().item<float>();
  }
  at::set_num_threads(threads_before);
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

TEST(SdfSampling, RayStorageGrowsAndCopiesKeepTheirOwnFrames) {
  RayBank grown(0.07, 12.0), reserved(0.07, 12.0);
  reserved.reserve(3 * 16 * 12);
  for (int f = 0; f < 3; ++f) {
    grown.add_frame(plane_frame(1.0 + f, {0, 0, 0}, f));
    reserved.add_frame(plane_frame(1.0 + f, {0, 0, 0}, f));
  }
  ASSERT_EQ(grown.num_rays(), 3 * 191);
  EXPECT_TRUE(grown.dirs().equal(reserved.dirs()));
  EXPECT_TRUE(grown.depth().equal(reserved.depth()));
  EXPECT_EQ(grown.depth().narrow(0, 191, 191).max().item<float>(), 2.0f);

  // A copy under other poses shares the rays; frames added to either
  // afterwards stay with the one they were added to.
  RayBank moved = grown.with_poses(grown.R_world_sensor().clone(), grown.t_world_sensor() + 1.0f);
  const auto before = grown.depth().clone();
  grown.add_frame(plane_frame(5.0, {0, 0, 0}, 3));
  moved.add_frame(plane_frame(7.0, {0, 0, 0}, 3));
  EXPECT_TRUE(grown.depth().narrow(0, 0, before.size(0)).equal(before));
  EXPECT_TRUE(moved.depth().narrow(0, 0, before.size(0)).equal(before));
  EXPECT_EQ(grown.depth().narrow(0, before.size(0), 191).min().item<float>(), 5.0f);
  EXPECT_EQ(moved.depth().narrow(0, before.size(0), 191).min().item<float>(), 7.0f);
  EXPECT_EQ(moved.frame_offset()[3].item<int64_t>(), 3 * 191);
}

TEST(SdfSampling, SurfacePointsMatchTheTensorTransformAcrossFrames) {
  // Frames with rotations, different ray counts and one without valid depth;
  // each point is R_f (depth * dir) + t_f of its own frame.
  RayBank bank(0.07, 12.0);
  torch::manual_seed(3);
  for (int f = 0; f < 5; ++f) {
    Frame fr = plane_frame(1.0 + f, {0.5 * f, -1.0, 0.2 * f}, f);
    if (f == 2) fr.depth.zero_();
    if (f == 3) fr.depth.slice(0, 0, 6).zero_();
    fr.depth.add_(torch::rand_like(fr.depth) * (fr.depth > 0).to(torch::kFloat32));
    fr.T_world_sensor.block<3, 3>(0, 0) =
        Eigen::AngleAxisd(0.3 * f + 0.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    bank.add_frame(fr);
  }
  const auto frame = torch::searchsorted(bank.frame_offset(), torch::arange(bank.num_rays()), false, true) - 1;
  const auto local = bank.dirs() * bank.depth().unsqueeze(1);
  const auto expected = torch::bmm(bank.R_world_sensor().index_select(0, frame), local.unsqueeze(2)).squeeze(2) +
                        bank.t_world_sensor().index_select(0, frame);
  const auto all = bank.surface_points(bank.num_rays(), 0);
  ASSERT_EQ(all.sizes(), expected.sizes());
  EXPECT_TRUE(torch::allclose(all, expected, 1e-6, 1e-5));
  const auto some = bank.surface_points(100, 7);
  ASSERT_EQ(some.size(0), 100);
  // Every subset point is one of the bank's points (nearest is at distance 0).
  EXPECT_LT(std::get<0>(torch::cdist(some.to(torch::kFloat64), expected.to(torch::kFloat64)).min(1)).max().item<double>(), 1e-5);
}

}  // namespace
}  // namespace higs
