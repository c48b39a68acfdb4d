// Trajectory files (TUM, KITTI, EuRoC) and timestamp association, on files
// the test writes itself and on the shared evo trajectories.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>

#include "core/base/error.h"
#include "core/geometry/trajectory.h"
#include "support/test_util.h"
#include "support/trajectory_fixtures.h"

namespace higs {
namespace {

using test::pose;
using test::random_path;

TEST(TrajectoryIo, TumRoundTripKittiEurocAndErrors) {
  const std::string dir = test::temp_dir("traj_io");
  Trajectory t;
  const std::vector<Eigen::Matrix4d> path = random_path(5, 4);
  for (size_t i = 0; i < path.size(); ++i) {
    t.timestamps_s.push_back(1305031102.175304 + 0.033 * i);
    t.T_world_sensor.push_back(path[i]);
  }
  write_tum_trajectory(dir + "/t.txt", t);
  const Trajectory r = read_tum_trajectory(dir + "/t.txt");
  ASSERT_EQ(r.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(r.timestamps_s[i], t.timestamps_s[i], 1e-6);
    EXPECT_LT((r.T_world_sensor[i] - path[i]).cwiseAbs().maxCoeff(), 1e-9);
  }

  std::ofstream(dir + "/k.txt") << "1 0 0 1.5 0 1 0 2 0 0 1 3\n0 -1 0 0 1 0 0 0 0 0 1 0\n";
  std::ofstream(dir + "/times.txt") << "0.0\n1.0e-1\n";
  const Trajectory k = read_kitti_trajectory(dir + "/k.txt", dir + "/times.txt");
  ASSERT_EQ(k.size(), 2u);
  EXPECT_DOUBLE_EQ(k.T_world_sensor[0](1, 3), 2.0);
  EXPECT_DOUBLE_EQ(k.T_world_sensor[1](0, 1), -1.0);
  EXPECT_DOUBLE_EQ(k.timestamps_s[1], 0.1);

  std::ofstream(dir + "/gt.csv")
      << "#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x\n"
      << "1403715524907143168,1,2,3,0.7071067811865476,0,0,0.7071067811865476,0\n";
  const Trajectory e = read_euroc_groundtruth(dir + "/gt.csv");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e.timestamps_s[0], 1403715524.907143168, 1e-6);
  EXPECT_NEAR(e.T_world_sensor[0](1, 0), 1.0, 1e-12);  // 90 degrees about z
  EXPECT_DOUBLE_EQ(e.T_world_sensor[0](2, 3), 3.0);

  std::ofstream(dir + "/bad.txt") << "# header\n0 0 0 0 0 0 0 1\n1 0 0 x 0 0 0 1\n";
  try {
    read_tum_trajectory(dir + "/bad.txt");
    FAIL() << "malformed line accepted";
  } catch (const Error& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("bad.txt"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  }
  std::ofstream(dir + "/short.txt") << "0 0 0 0 0 0 1\n";
  EXPECT_THROW(read_tum_trajectory(dir + "/short.txt"), Error);
  EXPECT_THROW(read_kitti_trajectory(dir + "/k.txt", dir + "/bad.txt"), Error);
  EXPECT_THROW(read_tum_trajectory(dir + "/missing.txt"), Error);
}

TEST(TrajectoryIo, AssociateGreedyByTimeDifference) {
  const std::vector<double> a = {0.0, 1.0, 2.0, 3.0};
  const std::vector<double> b = {0.005, 1.02, 1.995, 2.004, 10.0};
  using Pairs = std::vector<std::pair<size_t, size_t>>;
  // 1.0 has no partner within 0.01 s; 2.0 takes 2.004 (0.004 s) over
  // 1.995 (0.005 s); 3.0 and 10.0 stay unmatched.
  EXPECT_EQ(associate_timestamps(a, b, 0.01), (Pairs{{0, 0}, {2, 3}}));
  // Greedy by difference: 2.0 would take 2.003, so 2.006 goes to 2.009.
  EXPECT_EQ(associate_timestamps({2.0, 2.009}, {2.003, 2.006}, 0.01), (Pairs{{0, 0}, {1, 1}}));
  EXPECT_EQ(associate_timestamps(a, {1.0, 2.0}, 0.01, 1.0), (Pairs{{2, 0}, {3, 1}}));
}

TEST(TrajectoryData, ReadsEvoTrajectoryFiles) {
  HIGS_REQUIRE_DATA(dir, "evo-trajectories/data");
  const Trajectory tum = read_tum_trajectory(dir + "/freiburg1_xyz-groundtruth.txt");
  EXPECT_EQ(tum.size(), 3000u);
  const Trajectory est = read_tum_trajectory(dir + "/freiburg1_xyz-rgbdslam.txt");
  const auto [a, b] = associate(tum, est, 0.01);
  EXPECT_GT(a.size(), est.size() / 2);
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_LT(std::abs(a.timestamps_s[i] - b.timestamps_s[i]), 0.01);
  }
  const Trajectory euroc = read_euroc_groundtruth(dir + "/V102_groundtruth.csv");
  EXPECT_EQ(euroc.size(), 16702u);
  const Trajectory kitti =
      read_kitti_trajectory(dir + "/KITTI_00_gt.txt", dir + "/KITTI_00_gt_times.txt");
  EXPECT_EQ(kitti.timestamps_s.size(), 4541u);
  EXPECT_GT(kitti.timestamps_s.back(), kitti.timestamps_s.front());
}

}  // namespace
}  // namespace higs
