// Outdoor world and spinning LiDAR: size, determinism, points on surfaces.
#include <gtest/gtest.h>

#include <set>

#include "core/synth/lidar.h"
#include "core/synth/outdoor.h"
#include "core/synth/sdf.h"

namespace higs::synth {
namespace {

// Sensor-frame points -> world frame.
torch::Tensor to_world(const Frame& f) {
  const Eigen::Matrix4d& T = f.T_world_sensor;
  torch::Tensor R = torch::empty({3, 3}), t = torch::empty({3});
  for (int i = 0; i < 3; ++i) {
    t[i] = T(i, 3);
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
  }
  return f.points.matmul(R.t()) + t;
}

TEST(SynthOutdoor, LargeVariedDeterministicWorld) {
  const OutdoorWorld w = generate_outdoor_world(3);
  EXPECT_GE(w.ground_max.x() - w.ground_min.x(), 100.0);
  EXPECT_GE(w.ground_max.y() - w.ground_min.y(), 100.0);
  EXPECT_GT(w.objects.size(), 100u);
  std::set<std::string> cats;
  for (const auto& o : w.objects) cats.insert(o.category);
  EXPECT_EQ(cats, (std::set<std::string>{"building", "car", "pole", "tree"}));
  const OutdoorWorld w2 = generate_outdoor_world(3);
  ASSERT_EQ(w.objects.size(), w2.objects.size());
  for (size_t i = 0; i < w.objects.size(); ++i) {
    ASSERT_EQ(w.objects[i].aabb_min, w2.objects[i].aabb_min);
    ASSERT_EQ(w.objects[i].aabb_max, w2.objects[i].aabb_max);
  }
  const OutdoorWorld w3 = generate_outdoor_world(4);
  EXPECT_FALSE(w3.objects.size() == w.objects.size() && w3.objects[0].aabb_max == w.objects[0].aabb_max);
  EXPECT_THROW(OutdoorWorldConfig::from_json(Json{{"blocks", 3}}, "outdoor"), Error);
}

TEST(SynthOutdoor, StreetTrajectoryIsFreeSmoothAndLong) {
  const OutdoorWorld w = generate_outdoor_world(5);
  StreetTrajectoryConfig tc;
  tc.num_poses = 400;
  const Trajectory t = street_trajectory(w, tc);
  ASSERT_EQ(t.size(), 400u);
  const SynthGeometry g = make_outdoor_geometry(w);
  torch::Tensor c = torch::empty({400, 3});
  double length = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    for (int k = 0; k < 3; ++k) c[i][k] = t.T_world_cam[i](k, 3);
    if (i > 0) {
      const double step = (t.T_world_cam[i].topRightCorner<3, 1>() - t.T_world_cam[i - 1].topRightCorner<3, 1>()).norm();
      EXPECT_NEAR(step, tc.speed_mps / tc.rate_hz, 0.02);
      length += step;
    }
  }
  EXPECT_GT(length, 300.0);
  EXPECT_GT(objects_sdf(g, c).min().item<float>(), 1.0f);
}

TEST(SynthLidar, PointsLieOnSurfaces) {
  const OutdoorWorld w = generate_outdoor_world(6);
  const SynthGeometry g = make_outdoor_geometry(w);
  LidarConfig lc;
  lc.range_noise_m = 0.0;
  const LidarSimulator lidar(g, lc);
  StreetTrajectoryConfig tc;
  tc.num_poses = 30;
  const Trajectory t = street_trajectory(w, tc);
  for (size_t i : {0u, 17u, 29u}) {
    const Frame f = lidar.scan(t.T_world_cam[i], static_cast<int64_t>(i), t.timestamps_s[i]);
    EXPECT_EQ(f.sensor, SensorKind::kLidar);
    ASSERT_EQ(f.points.dim(), 2);
    EXPECT_GT(f.points.size(0), 32 * 1024 / 3);
    EXPECT_EQ(f.instance.size(0), f.points.size(0));
    const torch::Tensor r = f.points.norm(2, 1);
    EXPECT_LE(r.max().item<float>(), lc.max_range_m + 1e-3);
    EXPECT_GE(r.min().item<float>(), lc.min_range_m);
    EXPECT_LT(geometry_sdf(g, to_world(f)).abs().max().item<float>(), 2e-3f);
    EXPECT_GT((f.instance >= 0).sum().item<int64_t>(), 1000) << "sees buildings";
    EXPECT_GT((f.instance == kFloor).sum().item<int64_t>(), 1000) << "sees the ground";
  }
}

TEST(SynthLidar, NoiseDeterministicAndBruteForceAgrees) {
  const OutdoorWorld w = generate_outdoor_world(7);
  const SynthGeometry g = make_outdoor_geometry(w);
  LidarConfig lc;
  lc.azimuth_steps = 256;
  lc.max_range_m = 1000;  // beyond the world: noise cannot move a return across the cut
  StreetTrajectoryConfig tc;
  tc.num_poses = 2;
  const Trajectory t = street_trajectory(w, tc);
  const LidarSimulator fast(g, lc), slow(g, lc, RayAccel::kBruteForce);
  const Frame a = fast.scan(t.T_world_cam[1], 1), b = slow.scan(t.T_world_cam[1], 1);
  EXPECT_TRUE(torch::equal(a.points, b.points));
  EXPECT_TRUE(torch::equal(a.instance, b.instance));
  EXPECT_FALSE(torch::equal(a.points, fast.scan(t.T_world_cam[1], 2).points));
  // The noise has the configured spread along the beam.
  LidarConfig clean = lc;
  clean.range_noise_m = 0;
  const Frame c = LidarSimulator(g, clean).scan(t.T_world_cam[1], 1);
  ASSERT_EQ(c.points.size(0), a.points.size(0));
  const torch::Tensor dr = a.points.norm(2, 1) - c.points.norm(2, 1);
  EXPECT_NEAR(dr.std().item<float>(), lc.range_noise_m, 0.1 * lc.range_noise_m);
}

}  // namespace
}  // namespace higs::synth
