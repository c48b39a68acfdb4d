#include "slam/tracking/frame_tracker.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"
#include "core/geometry/trajectory_metrics.h"
#include "core/synth/odometry.h"
#include "support/scene_fixtures.h"

namespace higs {
namespace {

TEST(FrameTracker, RecoversAKnownPerturbationOnAnExactRoomMap) {
  const auto ds = test::small_room(2, 12);
  SdfMap map = test::exact_room_map(*ds);
  SdfField field = map.field();
  for (auto& p : field->parameters()) p.set_requires_grad(false);
  const WorldSdf sdf = [&field](const torch::Tensor& p) { return field->forward(p); };

  TrackingConfig c;
  c.iterations = 200;
  c.learning_rate = 2e-3;
  c.final_lr_factor = 1.0;  // a constant step: the start error is far larger than a frame's
  c.trust_region.radius_m = 0.2;  // wider than the 3 deg / 5 cm start error
  for (int k : {3, 8}) {
    const Frame f = ds->frame(k);
    Eigen::Matrix<double, 6, 1> xi;
    const double rot = 3.0 * M_PI / 180.0;
    xi << rot * 0.6, -rot * 0.8, 0.0, 0.03, -0.04, 0.0;  // |omega| = 3 deg, |v| = 5 cm
    const Eigen::Matrix4d T_hat = f.T_world_sensor * synth::se3_exp(xi);
    const FrameSamples s = sample_frame(f, c.sampling, 7);
    const TrackingResult r = track_frame(sdf, s, T_hat, c);
    const Eigen::Matrix4d E = f.T_world_sensor.inverse() * r.T_world_sensor;
    EXPECT_LT(rotation_angle_deg(E.topLeftCorner<3, 3>()), 0.3) << "frame " << k;
    EXPECT_LT(E.block(0, 3, 3, 1).norm(), 0.01) << "frame " << k;
    EXPECT_LT(r.final_cost, r.initial_cost);
  }
}

TEST(FrameTracker, TheTrueStartStaysPutAndConverges) {
  const auto ds = test::small_room(2, 6);
  SdfMap map = test::exact_room_map(*ds);
  SdfField field = map.field();
  for (auto& p : field->parameters()) p.set_requires_grad(false);
  const Frame f = ds->frame(2);
  TrackingConfig c;
  const TrackingResult r = track_frame([&field](const torch::Tensor& p) { return field->forward(p); },
                                       sample_frame(f, c.sampling, 3), f.T_world_sensor, c);
  const Eigen::Matrix4d E = f.T_world_sensor.inverse() * r.T_world_sensor;
  EXPECT_LT(E.block(0, 3, 3, 1).norm(), 0.005);
  EXPECT_LT(rotation_angle_deg(E.topLeftCorner<3, 3>()), 0.2);
  EXPECT_LE(r.iterations, c.iterations);
}

TEST(FrameTracker, SamplesLieInTheSensorFrameAlongValidRays) {
  const auto ds = test::small_room(2, 3);
  Frame f = ds->frame(1);
  const FrameSamples s = sample_frame(f, TrackingConfig::default_sampling(), 1);
  ASSERT_EQ(s.points_sensor.size(1), 3);
  EXPECT_EQ(s.points_sensor.size(0), s.bound.size(0));
  // Camera frame: every sample is in front of the camera.
  EXPECT_GT(s.points_sensor.select(1, 2).min().item<double>(), 0.0);
  f.depth = torch::zeros_like(f.depth);
  EXPECT_THROW(sample_frame(f, TrackingConfig::default_sampling(), 1), Error);
}

}  // namespace
}  // namespace higs
