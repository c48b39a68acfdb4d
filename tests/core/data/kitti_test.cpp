#include "core/data/kitti.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "core/data/dataset_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

torch::Tensor fixture_scan(int i) {
  auto g = at::detail::createCPUGenerator(300 + i);
  auto p = torch::rand({50 + 10 * i, 4}, g, torch::kFloat32) * 20.0 - 10.0;
  p[0].slice(0, 0, 3).zero_();  // a "no return" point
  return p;
}

Eigen::Matrix4d fixture_tr() {  // T_cam0_velo: KITTI-like axis swap + offset
  Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
  T(0, 1) = -1;
  T(1, 2) = -1;
  T(2, 0) = 1;
  T(3, 3) = 1;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.01, -0.07, -0.27);
  return T;
}

// KITTI odometry tree: <root>/sequences/07/{velodyne/*.bin, calib.txt, times.txt}
// and <root>/poses/07.txt (3x4 T_world_cam0 per line).
std::string write_kitti_fixture(const std::string& name) {
  const auto root = test::temp_dir(name);
  const auto seq = root + "/sequences/07";
  std::string poses, times;
  for (int i = 0; i < 3; ++i) {
    char n[32];
    std::snprintf(n, sizeof(n), "%06d.bin", i);
    std::filesystem::create_directories(seq + "/velodyne");
    write_kitti_bin(seq + "/velodyne/" + n, fixture_scan(i));
    poses += test::matrix_text(test::fixture_pose(i), 3, true);
    times += std::to_string(0.1037 * i) + "\n";
  }
  test::write_text(root + "/poses/07.txt", poses);
  test::write_text(seq + "/times.txt", times);
  test::write_text(seq + "/calib.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: " + test::matrix_text(fixture_tr(), 3, true));
  return seq;
}

TEST(KittiLidar, ReadsBinScansPosesAndCalib) {
  const auto seq = write_kitti_fixture("kitti_fixture");
  KittiLidarDataset ds(seq);
  ASSERT_EQ(ds.size(), 3);
  EXPECT_EQ(ds.sensor(), SensorKind::kLidar);
  EXPECT_LT(test::pose_diff(ds.T_cam_velo(), fixture_tr()), 1e-9);
  for (int i = 0; i < 3; ++i) {
    const Frame f = ds.frame(i);
    EXPECT_EQ(f.sensor, SensorKind::kLidar);
    const auto expect = fixture_scan(i).slice(0, 1).slice(1, 0, 3);  // zero point dropped
    ASSERT_EQ(f.points.sizes(), expect.sizes());
    EXPECT_TRUE(torch::equal(f.points, expect));
    const Eigen::Matrix4d T_world_velo = fixture_tr().inverse() * test::fixture_pose(i) * fixture_tr();
    EXPECT_LT(test::pose_diff(f.T_world_sensor, T_world_velo), 1e-9);
    EXPECT_NEAR(f.timestamp_s, 0.1037 * i, 1e-6);
  }
}

TEST(KittiLidar, RangeGateAndNonFinitePoints) {
  const auto dir = test::temp_dir("kitti_gate");
  auto p = torch::tensor({{1.f, 0.f, 0.f, 0.f}, {0.f, 5.f, 0.f, 0.f}, {NAN, 0.f, 0.f, 0.f}, {0.f, 0.f, 50.f, 0.f}});
  write_kitti_bin(dir + "/000000.bin", p);
  KittiOptions o;
  o.min_range_m = 2.0;
  o.max_range_m = 20.0;
  KittiLidarDataset ds(dir, o);
  EXPECT_EQ(ds.ground_truth(), nullptr);  // no poses file
  const auto pts = ds.frame(0).points;
  ASSERT_EQ(pts.size(0), 1);
  EXPECT_FLOAT_EQ(pts[0][1].item<float>(), 5.f);
}

TEST(KittiLidar, RejectsBadInput) {
  auto seq = write_kitti_fixture("kitti_bad");
  test::write_text(seq + "/velodyne/000001.bin", "0123456789");  // 10 bytes
  KittiLidarDataset ds(seq);
  test::expect_error([&] { ds.frame(1); }, {"frame 1", "000001.bin", "multiple of 16"});
  std::filesystem::remove(seq + "/velodyne/000002.bin");
  test::expect_error([&] { KittiLidarDataset d(seq); }, {"07.txt", "3 poses for 2 scans"});

  seq = write_kitti_fixture("kitti_bad_pose");
  Eigen::Matrix4d T = test::fixture_pose(1);
  T(0, 0) = 2.0;
  test::write_text(seq + "/poses.txt", test::matrix_text(test::fixture_pose(0), 3, true) +
                                           test::matrix_text(T, 3, true) +
                                           test::matrix_text(test::fixture_pose(2), 3, true));
  test::expect_error([&] { KittiLidarDataset d(seq); }, {"frame 1", "poses.txt", "not rigid"});
  test::write_text(seq + "/calib.txt", "P0: 1 0 0\n");
  test::expect_error([&] { KittiLidarDataset d(seq); }, {"calib.txt", "Tr"});
  test::expect_error([&] { KittiLidarDataset d(seq + "/none"); }, {"none", "does not exist"});
}

// Nearest-neighbour distance of each row of a to the set b (chunked brute force).
torch::Tensor nn_distance(const torch::Tensor& a, const torch::Tensor& b) {
  std::vector<torch::Tensor> out;
  for (int64_t s = 0; s < a.size(0); s += 64) {
    out.push_back(std::get<0>(torch::cdist(a.slice(0, s, s + 64), b).min(1)));
  }
  return torch::cat(out);
}

TEST(KittiLidar, RealScanPairWithReferenceTransform) {
  HIGS_REQUIRE_DATA(dir, "lidar-scan-pair");
  KittiLidarDataset ds(dir + "/data");
  ASSERT_EQ(ds.size(), 2);
  ASSERT_NE(ds.ground_truth(), nullptr);
  const Frame src = ds.frame(0), tgt = ds.frame(1);  // sorted: source, target
  EXPECT_NE(src.source.find("source.ply"), std::string::npos);
  // 69,792 stored vertices, 5,107 of them (0,0,0) "no return" points.
  EXPECT_EQ(src.points.size(0), 69792 - 5107);
  EXPECT_LE(tgt.points.size(0), 69088);
  EXPECT_TRUE(tgt.T_world_sensor.isIdentity());
  EXPECT_NEAR(src.T_world_sensor(0, 3), 0.488882, 1e-6);
  // Source points mapped by T_target_source land on the target scan. Off-ground
  // points (above the sensor, 3-20 m) tell the transform from identity and from
  // its inverse; nearest-neighbour distances are bounded below by the scan's
  // point spacing, so compare means rather than expect zero.
  const auto r = src.points.norm(2, 1);
  const auto sel = src.points.index({(r > 3.0) & (r < 20.0) & (src.points.select(1, 2) > 0.0)});
  const auto sample = sel.slice(0, 0, sel.size(0), std::max<int64_t>(1, sel.size(0) / 800));
  auto mean_nn = [&](const Eigen::Matrix4d& T_target_source) {
    const Eigen::Matrix4f T = T_target_source.cast<float>();
    const auto M = torch::from_blob(const_cast<float*>(T.data()), {4, 4}, torch::kFloat32).t().clone();
    const auto moved = sample.matmul(M.slice(0, 0, 3).slice(1, 0, 3).t()) + M.slice(0, 0, 3).select(1, 3);
    return nn_distance(moved, tgt.points).mean().item<float>();
  };
  const float d_ref = mean_nn(src.T_world_sensor);
  EXPECT_LT(d_ref, 0.2f);
  EXPECT_LT(d_ref, 0.6f * mean_nn(Eigen::Matrix4d::Identity()));
  EXPECT_LT(d_ref, 0.6f * mean_nn(src.T_world_sensor.inverse()));
}

}  // namespace
}  // namespace higs
