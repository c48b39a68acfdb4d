#include "core/data/seven_scenes.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "support/dataset_fixtures.h"
#include "core/data/dataset_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

// A 3-frame sequence in the 7-Scenes layout with its own intrinsics.
std::string write_seven_scenes_fixture(const std::string& name) {
  const auto dir = test::temp_dir(name);
  const auto seq = dir + "/seq-01";
  for (int i = 0; i < 3; ++i) {
    char stem[64];
    std::snprintf(stem, sizeof(stem), "%s/frame-%06d", seq.c_str(), i * 5);
    std::filesystem::create_directories(seq);
    write_depth_png(std::string(stem) + ".depth.png", test::fixture_depth(32, 24, i), 1000.0);
    write_rgb(std::string(stem) + ".color.png", test::fixture_rgb(32, 24, i));
    test::write_text(std::string(stem) + ".pose.txt", test::matrix_text(test::fixture_pose(i)));
  }
  test::write_text(dir + "/camera-intrinsics.txt", "25 0 15.5\n0 26 11.5\n0 0 1\n");
  return dir;
}

TEST(SevenScenes, ReadsTheLayoutWrittenByTheTest) {
  const auto dir = write_seven_scenes_fixture("7s_fixture");
  SevenScenesDataset ds(dir);  // scene folder: the single seq-01 is found
  ASSERT_EQ(ds.size(), 3);
  EXPECT_EQ(ds.sensor(), SensorKind::kRgbd);
  EXPECT_EQ(ds.camera().width, 32);
  EXPECT_DOUBLE_EQ(ds.camera().fy, 26.0);
  EXPECT_DOUBLE_EQ(ds.camera().cx, 15.5);  // K from the parent folder
  for (int i = 0; i < 3; ++i) {
    const Frame f = ds.frame(i);
    EXPECT_TRUE(torch::allclose(f.depth, test::quantised(test::fixture_depth(32, 24, i), 1000.0), 0, 1e-6));
    EXPECT_TRUE(torch::equal(f.rgb, test::fixture_rgb(32, 24, i)));
    EXPECT_LT(test::pose_diff(f.T_world_sensor, test::fixture_pose(i)), 1e-9);
    EXPECT_DOUBLE_EQ(f.timestamp_s, i * 5 / 30.0);
  }
  ASSERT_NE(ds.ground_truth(), nullptr);
  EXPECT_EQ(ds.ground_truth()->T_world_sensor.size(), 3u);
  test::expect_error([&] { ds.frame(3); }, {"frame index 3", "3 frames"});
}

TEST(SevenScenes, RejectsBadInputNamingFileAndFrame) {
  const auto dir = write_seven_scenes_fixture("7s_bad");
  const auto seq = dir + "/seq-01";
  // Non-rigid pose (scaled rotation) in frame 1.
  Eigen::Matrix4d T = test::fixture_pose(1);
  T.topLeftCorner<3, 3>() *= 1.1;
  test::write_text(seq + "/frame-000005.pose.txt", test::matrix_text(T));
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"frame 1", "frame-000005.pose.txt", "not rigid"});
  // NaN pose.
  T = test::fixture_pose(1);
  T(0, 3) = std::nan("");
  test::write_text(seq + "/frame-000005.pose.txt", test::matrix_text(T));
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"frame 1", "NaN"});
  // Bad last row.
  T = test::fixture_pose(1);
  T(3, 0) = 0.5;
  test::write_text(seq + "/frame-000005.pose.txt", test::matrix_text(T));
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"frame 1", "last row"});
  // Missing pose file.
  std::filesystem::remove(seq + "/frame-000005.pose.txt");
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"frame 1", "frame-000005.pose.txt", "missing"});
  test::write_text(seq + "/frame-000005.pose.txt", test::matrix_text(test::fixture_pose(1)));

  // Images are checked when the frame is loaded.
  SevenScenesDataset ds(dir);
  write_depth_png(seq + "/frame-000010.depth.png", torch::ones({20, 32}), 1000.0);
  test::expect_error([&] { ds.frame(2); }, {"frame 2", "frame-000010.depth.png", "32x20", "expected 32x24"});
  test::write_text(seq + "/frame-000010.depth.png", "garbage");
  test::expect_error([&] { ds.frame(2); }, {"frame 2", "frame-000010.depth.png", "cannot decode"});
  write_rgb(seq + "/frame-000005.color.png", test::fixture_rgb(30, 24, 0));
  test::expect_error([&] { ds.frame(1); }, {"frame 1", "frame-000005.color.png", "30x24"});
  std::filesystem::remove(seq + "/frame-000000.depth.png");
  test::expect_error([&] { ds.frame(0); }, {"frame 0", "frame-000000.depth.png"});
}

TEST(SevenScenes, ATinyFirstDepthIsBlamedNotTheColourImage) {
  const auto dir = write_seven_scenes_fixture("7s_tiny_depth");
  write_depth_png(dir + "/seq-01/frame-000000.depth.png", torch::ones({1, 1}), 1000.0);
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"frame-000000.depth.png", "1x1", "camera-intrinsics.txt"});
}

TEST(SevenScenes, SeveralSequencesMustBeNamed) {
  const auto dir = write_seven_scenes_fixture("7s_two");
  std::filesystem::copy(dir + "/seq-01", dir + "/seq-02");
  test::expect_error([&] { SevenScenesDataset ds(dir); }, {"several sequences", "seq-01", "seq-02"});
  EXPECT_EQ(SevenScenesDataset(dir + "/seq-02").size(), 3);
}

TEST(SevenScenes, InvalidMarker65535AndDefaultCamera) {
  const auto dir = test::temp_dir("7s_default");
  cv::Mat m(480, 640, CV_16UC1, cv::Scalar(2000));
  m.at<uint16_t>(10, 20) = 65535;
  cv::imwrite(dir + "/frame-000000.depth.png", m);
  test::write_text(dir + "/frame-000000.pose.txt", test::matrix_text(Eigen::Matrix4d::Identity()));
  SevenScenesDataset ds(dir);
  EXPECT_DOUBLE_EQ(ds.camera().fx, 585.0);
  EXPECT_DOUBLE_EQ(ds.camera().cy, 240.0);
  const Frame f = ds.frame(0);
  EXPECT_FLOAT_EQ(f.depth[10][20].item<float>(), 0.f);
  EXPECT_FLOAT_EQ(f.depth[0][0].item<float>(), 2.f);
  EXPECT_FALSE(f.rgb.defined());
}

TEST(SevenScenes, RealRedkitchen) {
  HIGS_REQUIRE_DATA(dir, "7scenes-redkitchen");
  SevenScenesDataset ds(dir);  // finds data/
  ASSERT_EQ(ds.size(), 133);
  EXPECT_DOUBLE_EQ(ds.camera().fx, 585.0);
  EXPECT_EQ(ds.camera().width, 640);
  const Frame f0 = ds.frame(0);
  EXPECT_EQ(f0.rgb.sizes(), (std::vector<int64_t>{480, 640, 3}));
  const auto valid = f0.depth > 0;
  EXPECT_NEAR(valid.to(torch::kFloat).mean().item<float>(), 0.89, 0.02);
  EXPECT_GT(f0.depth.index({valid}).min().item<float>(), 0.7f);
  EXPECT_LT(f0.depth.max().item<float>(), 3.6f);
  const Eigen::Matrix4d raw = read_matrix4_file(dir + "/data/frame-000000.pose.txt", 0);
  // The stored rotation is orthonormal to ~5e-5; the loader projects it onto SO(3).
  EXPECT_LT(test::pose_diff(f0.T_world_sensor, raw), 2e-4);
  const Eigen::Matrix3d R = f0.T_world_sensor.topLeftCorner<3, 3>();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  // Consecutive native-rate frames 150 and 151: the first 100 entries are every
  // 3rd frame of 0..297, then 150..199 in full; find 150 and 151 by file name.
  int64_t i150 = -1;
  for (int64_t i = 0; i < ds.size(); ++i) {
    if (ds.entry(i).depth_path.find("frame-000150.depth") != std::string::npos) i150 = i;
  }
  ASSERT_GE(i150, 0);
  ASSERT_NE(ds.entry(i150 + 1).depth_path.find("frame-000151.depth"), std::string::npos);
  EXPECT_GT(test::reprojection_agreement(ds.frame(i150), ds.frame(i150 + 1), 0.05), 0.9);
}

TEST(SevenScenes, RealSun3dStudyroom) {
  HIGS_REQUIRE_DATA(dir, "sun3d-studyroom-5");
  SevenScenesDataset ds(dir);
  ASSERT_EQ(ds.size(), 5);
  EXPECT_NEAR(ds.camera().fx, 570.342205, 1e-9);
  EXPECT_DOUBLE_EQ(ds.frame(4).timestamp_s, 422 / 30.0);
  const Frame f0 = ds.frame(0), f1 = ds.frame(1);
  EXPECT_EQ(f0.rgb.sizes(), (std::vector<int64_t>{480, 640, 3}));
  EXPECT_NEAR((f0.depth > 0).to(torch::kFloat).mean().item<float>(), 0.86, 0.03);
  EXPECT_GT(test::reprojection_agreement(f0, f1, 0.1), 0.8);
}

}  // namespace
}  // namespace higs
