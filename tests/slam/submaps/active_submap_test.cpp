#include "slam/submaps/active_submap.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/geometry/trajectory_metrics.h"
#include "support/scene_fixtures.h"
#include "slam/submaps/grid_growth.h"
#include "support/test_decoders.h"

namespace higs {
namespace {

TEST(ActiveSubmap, GrowsToCoverNewKeyframesAndRefusesBeyondItsLimits) {
  const auto ds = test::small_room(4, 100, 64, 48);
  const Frame f0 = ds->frame(0);
  SubmapConfig sc;
  sc.keyframes_per_submap = 100;
  sc.max_extent_m = 40.0;
  KeyframeMappingConfig mc;
  ActiveSubmap s(f0, f0.T_world_sensor, test::mean_decoder(), sc, mc, 1);
  EXPECT_EQ(s.num_keyframes(), 1);
  // Anchored at the first keyframe's position, with the world's axes.
  EXPECT_TRUE((s.T_world_submap().topLeftCorner<3, 3>().isIdentity()));
  EXPECT_TRUE(s.T_world_submap().col(3).isApprox(f0.T_world_sensor.col(3)));
  const GridSpec first = s.spec();
  for (int k = 10; k < 100; k += 10) {
    const Frame f = ds->frame(k);
    ASSERT_TRUE(s.add_keyframe(f, f.T_world_sensor)) << k;
  }
  EXPECT_GT(s.growths(), 0);
  EXPECT_TRUE(spec_contains(s.spec(), first.bounds_min, first.bounds_max));
  EXPECT_EQ(s.num_keyframes(), 10);
  EXPECT_GT(s.map(3), 0.0);

  // Keyframe limit and extent limit: refused, nothing changes.
  SubmapConfig tight = sc;
  tight.keyframes_per_submap = 2;
  ActiveSubmap t(f0, f0.T_world_sensor, test::mean_decoder(), tight, mc, 1);
  EXPECT_TRUE(t.add_keyframe(ds->frame(1), ds->frame(1).T_world_sensor));
  EXPECT_FALSE(t.add_keyframe(ds->frame(2), ds->frame(2).T_world_sensor));
  EXPECT_EQ(t.num_keyframes(), 2);
  SubmapConfig small = sc;
  small.max_extent_m = 1.0;
  ActiveSubmap u(f0, f0.T_world_sensor, test::mean_decoder(), small, mc, 1);
  const GridSpec before = u.spec();
  EXPECT_FALSE(u.add_keyframe(ds->frame(50), ds->frame(50).T_world_sensor));
  EXPECT_EQ(u.spec(), before);
  EXPECT_EQ(u.num_keyframes(), 1);
}

TEST(ActiveSubmap, JointWindowMovesPosesButNeverTheAnchor) {
  const auto ds = test::small_room(4, 100, 64, 48);
  SubmapConfig sc;
  KeyframeMappingConfig mc;
  mc.joint_window = true;
  mc.pose_learning_rate = 1e-3;
  const Frame f0 = ds->frame(0);
  ActiveSubmap s(f0, f0.T_world_sensor, test::mean_decoder(), sc, mc, 2);
  for (int k : {3, 6, 9}) ASSERT_TRUE(s.add_keyframe(ds->frame(k), ds->frame(k).T_world_sensor));
  s.map(5);
  const auto poses = s.keyframe_poses();
  ASSERT_EQ(poses.size(), 4u);
  EXPECT_TRUE(poses[0].isApprox(f0.T_world_sensor, 1e-12));
  double moved = 0;
  for (size_t k = 1; k < poses.size(); ++k) moved += (poses[k] - ds->frame(int(3 * k)).T_world_sensor).norm();
  EXPECT_GT(moved, 0.0);
  const SdfSubmap part = s.finish();
  ASSERT_TRUE(part.field);
  ASSERT_TRUE(part.observed);
  EXPECT_EQ(part.observed->spec().bounds_min, s.spec().bounds_min);
}

}  // namespace
}  // namespace higs
