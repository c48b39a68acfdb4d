#include "core/data/open_dataset.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "core/data/kitti.h"
#include "support/test_util.h"

namespace higs {
namespace {

const std::string kIdentity = test::matrix_text(Eigen::Matrix4d::Identity());

std::string tum_folder(const std::string& root) {
  const auto d = root + "/tum";
  write_depth_png(d + "/depth/1.png", test::fixture_depth(640, 480, 0), 5000.0);
  test::write_text(d + "/depth.txt", "1.0 depth/1.png\n");
  test::write_text(d + "/rgb.txt", "");
  return d;
}

std::string scannet_folder(const std::string& root) {
  const auto d = root + "/scannet";
  write_depth_png(d + "/depth/0.png", test::fixture_depth(8, 6, 0), 1000.0);
  test::write_text(d + "/pose/0.txt", kIdentity);
  test::write_text(d + "/intrinsic/intrinsic_depth.txt", "5 0 4 0\n0 5 3 0\n0 0 1 0\n0 0 0 1\n");
  return d;
}

std::string replica_folder(const std::string& root) {
  const auto d = root + "/replica";
  write_depth_png(d + "/office9/results/depth000000.png", test::fixture_depth(8, 6, 0), 6553.5);
  test::write_text(d + "/office9/traj.txt", test::matrix_text(Eigen::Matrix4d::Identity(), 4, true));
  test::write_text(d + "/cam_params.json", R"({"camera": {"w": 8, "h": 6, "fx": 5, "fy": 5, "cx": 4, "cy": 3, "scale": 6553.5}})");
  return d;
}

std::string sevenscenes_folder(const std::string& root) {
  const auto d = root + "/7scenes/seq-01";
  write_depth_png(d + "/frame-000000.depth.png", test::fixture_depth(8, 6, 0), 1000.0);
  test::write_text(d + "/frame-000000.pose.txt", kIdentity);
  test::write_text(d + "/camera-intrinsics.txt", "5 0 4\n0 5 3\n0 0 1\n");
  return root + "/7scenes";
}

std::string kitti_folder(const std::string& root) {
  const auto d = root + "/kitti";
  std::filesystem::create_directories(d + "/velodyne");
  write_kitti_bin(d + "/velodyne/000000.bin", torch::ones({5, 4}));
  return d;
}

TEST(OpenDataset, DetectsEveryFolderFormat) {
  const auto root = test::temp_dir("open_detect");
  const std::pair<std::string, std::string> cases[] = {
      {tum_folder(root), "tum"},         {scannet_folder(root), "scannet"},
      {replica_folder(root), "replica"}, {sevenscenes_folder(root), "7scenes"},
      {kitti_folder(root), "kitti"}};
  for (const auto& [path, kind] : cases) {
    EXPECT_EQ(detect_dataset_format(path), kind) << path;
    const auto bare = open_dataset(path);
    EXPECT_EQ(bare->name(), kind);
    EXPECT_EQ(bare->size(), 1);
    const auto named = open_dataset(kind + ":" + path);
    EXPECT_EQ(named->name(), kind);
  }
  EXPECT_EQ(open_dataset("kitti:" + root + "/kitti")->sensor(), SensorKind::kLidar);
  EXPECT_EQ(open_dataset(root + "/tum")->frame(0).depth.size(1), 640);
}

TEST(OpenDataset, ErrorsListTheAcceptedForms) {
  const auto root = test::temp_dir("open_err");
  test::expect_error([&] { open_dataset(root + "/absent"); }, {"absent", "no such folder", "tum:PATH", "synthdir:PATH"});
  test::write_text(root + "/empty/readme.txt", "nothing here");
  test::expect_error([&] { open_dataset(root + "/empty"); }, {"not recognised", "kitti:PATH", "7scenes:PATH"});
  test::expect_error([&] { open_dataset(""); }, {"empty dataset spec"});
  test::expect_error([&] { open_dataset("tum:"); }, {"lacks a PATH"});
  // A named format on a folder of another format fails in that loader.
  test::expect_error([&] { open_dataset("scannet:" + kitti_folder(root)); }, {"scannet", "depth/"});
}

TEST(OpenDataset, RealSharedFolders) {
  HIGS_REQUIRE_DATA(dir, "replica-office0");
  EXPECT_EQ(detect_dataset_format(dir), "replica");
  EXPECT_EQ(detect_dataset_format(test::data_dir() + "/7scenes-redkitchen"), "7scenes");
  EXPECT_EQ(detect_dataset_format(test::data_dir() + "/sun3d-studyroom-5"), "7scenes");
  EXPECT_EQ(detect_dataset_format(test::data_dir() + "/lidar-scan-pair/data"), "kitti");
}

}  // namespace
}  // namespace higs
