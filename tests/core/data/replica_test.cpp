#include "core/data/replica.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "core/data/dataset_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

// NICE-SLAM layout: <root>/cam_params.json, <root>/room0/{results/,traj.txt}.
std::string write_replica_fixture(const std::string& name, int frames, int poses) {
  const auto root = test::temp_dir(name);
  const auto scene = root + "/room0";
  std::string traj;
  for (int i = 0; i < poses; ++i) traj += test::matrix_text(test::fixture_pose(i), 4, true);
  test::write_text(scene + "/traj.txt", traj);
  for (int i = 0; i < frames; ++i) {
    char n[32];
    std::snprintf(n, sizeof(n), "%06d", i);
    write_depth_png(scene + "/results/depth" + n + ".png", test::fixture_depth(30, 17, i) * 0.5,
                    kDepthScaleReplica);
    write_rgb(scene + "/results/frame" + n + ".jpg", test::fixture_rgb(30, 17, i));
  }
  test::write_text(root + "/cam_params.json",
                   R"({"camera": {"w": 30, "h": 17, "fx": 15.0, "fy": 15.0, "cx": 14.5, "cy": 8.0, "scale": 6553.5}})");
  return root;
}

TEST(Replica, ReadsTheNiceSlamLayout) {
  const auto root = write_replica_fixture("replica_fixture", 3, 5);
  ReplicaDataset ds(root);  // the parent of the single scene folder
  ASSERT_EQ(ds.size(), 3);  // frames = images present; traj.txt lists more
  EXPECT_DOUBLE_EQ(ds.depth_scale(), 6553.5);
  EXPECT_EQ(ds.camera().height, 17);
  for (int i = 0; i < 3; ++i) {
    const Frame f = ds.frame(i);
    EXPECT_TRUE(torch::allclose(f.depth, test::quantised(test::fixture_depth(30, 17, i) * 0.5, 6553.5), 0, 1e-6));
    EXPECT_EQ(f.rgb.sizes(), (std::vector<int64_t>{17, 30, 3}));
    EXPECT_LT(test::pose_diff(f.T_world_sensor, test::fixture_pose(i)), 1e-9);
  }
  EXPECT_EQ(ReplicaDataset(root + "/room0").size(), 3);
}

TEST(Replica, RejectsBadInput) {
  auto root = write_replica_fixture("replica_short", 3, 2);
  test::expect_error([&] { ReplicaDataset ds(root); }, {"frame 2", "depth000002.png", "traj.txt", "2 lines"});

  root = write_replica_fixture("replica_badpose", 2, 2);
  Eigen::Matrix4d T = test::fixture_pose(1);
  T(1, 1) = 3.0;
  test::write_text(root + "/room0/traj.txt", test::matrix_text(test::fixture_pose(0), 4, true) +
                                                 test::matrix_text(T, 4, true));
  test::expect_error([&] { ReplicaDataset ds(root); }, {"frame 1", "traj.txt", "not rigid"});
  test::write_text(root + "/room0/traj.txt", "1 0 0 0 0 1 0 0\n");
  test::expect_error([&] { ReplicaDataset ds(root); }, {"traj.txt", "8 numbers", "expected 16"});

  root = write_replica_fixture("replica_size", 2, 2);
  test::write_text(root + "/cam_params.json",
                   R"({"camera": {"w": 32, "h": 17, "fx": 15.0, "fy": 15.0, "cx": 14.5, "cy": 8.0}})");
  ReplicaDataset ds(root);
  test::expect_error([&] { ds.frame(1); }, {"frame 1", "depth000001.png", "30x17", "expected 32x17"});
  std::filesystem::remove(root + "/cam_params.json");
  test::expect_error([&] { ReplicaDataset d(root); }, {"cam_params.json"});
}

TEST(Replica, RealOffice0) {
  HIGS_REQUIRE_DATA(dir, "replica-office0");
  ReplicaDataset ds(dir);
  ASSERT_EQ(ds.size(), 4);
  EXPECT_EQ(ds.camera().width, 1200);
  EXPECT_EQ(ds.camera().height, 680);
  EXPECT_DOUBLE_EQ(ds.camera().fx, 600.0);
  EXPECT_DOUBLE_EQ(ds.camera().cx, 599.5);
  EXPECT_DOUBLE_EQ(ds.depth_scale(), 6553.5);
  const Frame f0 = ds.frame(0), f3 = ds.frame(3);
  EXPECT_EQ(f0.rgb.sizes(), (std::vector<int64_t>{680, 1200, 3}));
  const auto valid = f0.depth > 0;
  EXPECT_GT(valid.to(torch::kFloat).mean().item<float>(), 0.99f);
  EXPECT_GT(f0.depth.index({valid}).min().item<float>(), 1.0f);
  EXPECT_LT(f0.depth.max().item<float>(), 3.7f);
  // traj.txt line 3 is frame 3's camera-to-world pose.
  const auto rows = read_number_rows(dir + "/office0/traj.txt");
  EXPECT_EQ(rows.size(), 2000u);
  EXPECT_LT(test::pose_diff(f3.T_world_sensor, matrix_from_row(rows[3], "traj", 4)), 1e-6);
  // Noise-free renders: depth, K and poses agree to a few millimetres.
  EXPECT_GT(test::reprojection_agreement(f0, f3, 0.02), 0.9);
  // office0_mesh.ply beside the scene folder is the ground-truth mesh.
  ASSERT_NE(ds.ground_truth(), nullptr);
  ASSERT_TRUE(ds.ground_truth()->mesh.has_value());
  EXPECT_EQ(ds.ground_truth()->mesh->num_faces(), 50000);
  ReplicaOptions no_mesh;
  no_mesh.mesh_file = "none";
  EXPECT_FALSE(ReplicaDataset(dir, no_mesh).ground_truth()->mesh.has_value());
}

}  // namespace
}  // namespace higs
