#include "core/data/tum.h"
#include "core/geometry/trajectory.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "support/dataset_fixtures.h"
#include "core/data/dataset_util.h"
#include "core/data/synth_folder.h"
#include "core/io/image_io.h"
#include "support/test_util.h"

namespace higs {
namespace {

// 4 depth frames at 30 Hz, colour 5 ms later (the last one 50 ms off),
// ground truth at 10 Hz from t = 0.02 s (so depth frame 0 has no pose).
std::string write_tum_fixture(const std::string& name) {
  const auto dir = test::temp_dir(name) + "/rgbd_dataset_freiburg2_desk";
  std::string depth_txt = "# depth maps\n# file: 'x.bag'\n# timestamp filename\n";
  std::string rgb_txt = "# color images\n";
  for (int i = 0; i < 4; ++i) {
    const double t = 100.0 + i / 30.0;
    char d[64], c[64];
    std::snprintf(d, sizeof(d), "depth/%.6f.png", t);
    const double tc = t + (i == 3 ? 0.05 : 0.005);
    std::snprintf(c, sizeof(c), "rgb/%.6f.png", tc);
    write_depth_png(dir + "/" + d, test::fixture_depth(16, 12, i), 5000.0);
    write_rgb(dir + "/" + c, test::fixture_rgb(16, 12, i));
    depth_txt += std::to_string(t) + " " + d + "\n";
    rgb_txt += std::to_string(tc) + " " + c + "\n";
  }
  Trajectory gt;
  for (int k = 0; k < 5; ++k) {
    gt.timestamps_s.push_back(100.02 + 0.1 * k);
    gt.T_world_sensor.push_back(test::fixture_pose(k));
  }
  test::write_text(dir + "/depth.txt", depth_txt);
  test::write_text(dir + "/rgb.txt", rgb_txt);
  write_tum_trajectory(dir + "/groundtruth.txt", gt);
  test::write_text(dir + "/intrinsics.json",
                   R"({"width": 16, "height": 12, "fx": 12.5, "fy": 12.0, "cx": 7.5, "cy": 5.5})");
  return dir;
}

TEST(Tum, AssociatesColourAndInterpolatesGroundTruth) {
  const auto dir = write_tum_fixture("tum_fixture");
  TumDataset ds(dir);
  ASSERT_EQ(ds.size(), 3);  // frame at t = 100.0 precedes the first pose
  EXPECT_EQ(ds.dropped_frames(), 1);
  EXPECT_DOUBLE_EQ(ds.camera().fx, 12.5);
  EXPECT_DOUBLE_EQ(ds.depth_scale(), 5000.0);
  const Frame f0 = ds.frame(0);
  EXPECT_NEAR(f0.timestamp_s, 100.0 + 1 / 30.0, 1e-6);
  EXPECT_TRUE(torch::allclose(f0.depth, test::quantised(test::fixture_depth(16, 12, 1), 5000.0), 0, 1e-6));
  EXPECT_TRUE(torch::equal(f0.rgb, test::fixture_rgb(16, 12, 1)));
  EXPECT_FALSE(ds.frame(2).rgb.defined());  // colour 50 ms away: not associated

  // t = 100.0333 lies between poses 0 (100.02) and 1 (100.12): s = 0.1333.
  const double s = (1 / 30.0 - 0.02) / 0.1;
  const Eigen::Matrix4d A = test::fixture_pose(0), B = test::fixture_pose(1);
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::Matrix3d(A.topLeftCorner<3, 3>()))
                                   .slerp(s, Eigen::Quaterniond(Eigen::Matrix3d(B.topLeftCorner<3, 3>())));
  const Eigen::Vector3d t = (1 - s) * A.topRightCorner<3, 1>() + s * B.topRightCorner<3, 1>();
  EXPECT_LT((f0.T_world_sensor.topLeftCorner<3, 3>() - q.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((f0.T_world_sensor.topRightCorner<3, 1>() - t).cwiseAbs().maxCoeff(), 1e-6);
  ASSERT_NE(ds.ground_truth(), nullptr);
}

// External VL features (rgbd_files.h): instance/NNNNNN.png + features/NNNNNN.bin
// in the frame order, read by every RGB-D loader; a table too short for its
// masks is an error naming both files and the frame.
TEST(Tum, ReadsExternalFeatureFilesBesideTheFrames) {
  const auto dir = write_tum_fixture("tum_features");
  std::filesystem::create_directories(dir + "/instance");
  std::filesystem::create_directories(dir + "/features");
  for (int i = 0; i < 3; ++i) {
    char stem[16];
    std::snprintf(stem, sizeof(stem), "%06d", i);
    auto inst = torch::full({12, 16}, -1, torch::kInt32);
    inst.slice(1, 0, 8).fill_(0);
    inst.slice(1, 8).fill_(i == 2 ? 2 : 1);  // frame 2 names a row its table lacks
    write_instance_png(dir + "/instance/" + stem + ".png", inst);
    write_feature_table(dir + "/features/" + stem + ".bin", torch::arange(2 * 5, torch::kFloat32).reshape({2, 5}) + i);
  }
  TumDataset ds(dir);
  const Frame f = ds.frame(1);
  ASSERT_TRUE(f.instance.defined());
  EXPECT_EQ(f.instance[0][9].item<int>(), 1);
  EXPECT_TRUE(torch::equal(f.instance_features, torch::arange(10, torch::kFloat32).reshape({2, 5}) + 1));
  test::expect_error([&] { ds.frame(2); }, {"frame 2", "000002.png", "000002.bin", "2 rows"});
}

TEST(Tum, DefaultIntrinsicsFollowTheFreiburgName) {
  const auto dir = write_tum_fixture("tum_default");
  std::filesystem::remove(dir + "/intrinsics.json");
  EXPECT_DOUBLE_EQ(TumDataset::default_camera(dir).fx, 520.9);  // freiburg2
  EXPECT_DOUBLE_EQ(TumDataset::default_camera("/data/rgbd_dataset_freiburg3_office").fx, 535.4);
  EXPECT_DOUBLE_EQ(TumDataset::default_camera("/data/seq").fx, 517.3);  // fr1 default
  TumDataset ds(dir);
  EXPECT_EQ(ds.camera().width, 640);
  // The 16x12 fixture images do not match the 640x480 default camera.
  test::expect_error([&] { ds.frame(0); }, {"frame 0", ".png", "16x12", "expected 640x480"});
}

TEST(Tum, WithoutGroundTruthPosesAreIdentity) {
  const auto dir = write_tum_fixture("tum_nogt");
  std::filesystem::remove(dir + "/groundtruth.txt");
  TumDataset ds(dir);
  EXPECT_EQ(ds.size(), 4);
  EXPECT_EQ(ds.ground_truth(), nullptr);
  EXPECT_TRUE(ds.frame(1).T_world_sensor.isIdentity());
}

TEST(Tum, RejectsBadInput) {
  const auto dir = write_tum_fixture("tum_bad");
  test::write_text(dir + "/groundtruth.txt", "100.0 0 0 0 0 0 0 2\n");
  test::expect_error([&] { TumDataset ds(dir); }, {"groundtruth.txt", "line 1", "quaternion norm"});
  test::write_text(dir + "/groundtruth.txt", "100.0 0 0 0 0 0 1\n");
  test::expect_error([&] { TumDataset ds(dir); }, {"groundtruth.txt", "expected 8"});
  test::write_text(dir + "/groundtruth.txt", "100.0 0 nan 0 0 0 0 1\n100.1 0 0 0 0 0 0 1\n");
  test::expect_error([&] { TumDataset ds(dir); }, {"groundtruth.txt", "NaN"});
  std::filesystem::remove(dir + "/groundtruth.txt");
  test::write_text(dir + "/depth.txt", "100.0\n");
  test::expect_error([&] { TumDataset ds(dir); }, {"depth.txt", "line 1", "timestamp path"});
  test::write_text(dir + "/depth.txt", "100.0 depth/none.png\n");
  TumDataset ds(dir);
  test::expect_error([&] { ds.frame(0); }, {"frame 0", "none.png"});
  std::filesystem::remove(dir + "/rgb.txt");
  test::expect_error([&] { TumDataset d(dir); }, {"rgb.txt"});
}

}  // namespace
}  // namespace higs
