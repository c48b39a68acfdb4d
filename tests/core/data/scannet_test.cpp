#include "core/data/scannet.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Frames 0, 1, 2, 10 (numeric order differs from name order), colour at twice
// the depth size (ScanNet colour is larger than depth), K as 4x4.
std::string write_scannet_fixture(const std::string& name) {
  const auto dir = test::temp_dir(name);
  for (int n : {0, 1, 2, 10}) {
    const auto s = std::to_string(n);
    write_depth_png(dir + "/depth/" + s + ".png", test::fixture_depth(20, 16, n), 1000.0);
    auto big = test::fixture_rgb(20, 16, n).repeat_interleave(2, 0).repeat_interleave(2, 1);
    write_rgb(dir + "/color/" + s + ".jpg", big.contiguous());
    test::write_text(dir + "/pose/" + s + ".txt", test::matrix_text(test::fixture_pose(n)));
  }
  test::write_text(dir + "/intrinsic/intrinsic_depth.txt",
                   "17.5 0 9.5 0\n0 17.0 7.5 0\n0 0 1 0\n0 0 0 1\n");
  return dir;
}

TEST(ScanNet, ReadsTheExportLayout) {
  const auto dir = write_scannet_fixture("scannet_fixture");
  ScanNetDataset ds(dir);
  ASSERT_EQ(ds.size(), 4);
  EXPECT_DOUBLE_EQ(ds.camera().fx, 17.5);
  EXPECT_DOUBLE_EQ(ds.camera().cy, 7.5);
  EXPECT_EQ(ds.camera().width, 20);
  const int numbers[] = {0, 1, 2, 10};
  for (int i = 0; i < 4; ++i) {
    const Frame f = ds.frame(i);
    EXPECT_TRUE(torch::allclose(f.depth, test::quantised(test::fixture_depth(20, 16, numbers[i]), 1000.0), 0, 1e-6));
    ASSERT_EQ(f.rgb.sizes(), (std::vector<int64_t>{16, 20, 3}));  // resized onto the depth grid
    EXPECT_LT(test::pose_diff(f.T_world_sensor, test::fixture_pose(numbers[i])), 1e-9);
    EXPECT_DOUBLE_EQ(f.timestamp_s, numbers[i] / 30.0);
  }
  // 2x2 blocks of one colour shrink back to that colour (JPEG loses a little).
  const auto diff = ds.frame(3).rgb.to(torch::kFloat) - test::fixture_rgb(20, 16, 10).to(torch::kFloat);
  EXPECT_LT(diff.abs().mean().item<float>(), 25.f);
}

TEST(ScanNet, InvalidPosesFailOrAreSkipped) {
  const auto dir = write_scannet_fixture("scannet_inf");
  test::write_text(dir + "/pose/2.txt", "-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
  test::expect_error([&] { ScanNetDataset ds(dir); }, {"frame 2", "pose/2.txt", "NaN or infinite", "skip_invalid_poses"});
  ScanNetOptions o;
  o.skip_invalid_poses = true;
  ScanNetDataset ds(dir, o);
  EXPECT_EQ(ds.size(), 3);
  EXPECT_EQ(ds.skipped_frames(), 1);
  EXPECT_LT(test::pose_diff(ds.frame(2).T_world_sensor, test::fixture_pose(10)), 1e-9);
}

TEST(ScanNet, RejectsBadInput) {
  auto dir = write_scannet_fixture("scannet_bad");
  test::write_text(dir + "/pose/1.txt", "1 0 0\n0 1 0\n0 0 1\n");
  test::expect_error([&] { ScanNetDataset ds(dir); }, {"frame 1", "pose/1.txt", "9 numbers"});
  std::filesystem::remove(dir + "/pose/1.txt");
  test::expect_error([&] { ScanNetDataset ds(dir); }, {"frame 1", "pose/1.txt", "missing"});

  dir = write_scannet_fixture("scannet_bad2");
  ScanNetDataset ds(dir);
  write_depth_png(dir + "/depth/10.png", torch::ones({16, 21}), 1000.0);
  test::expect_error([&] { ds.frame(3); }, {"frame 3", "depth/10.png", "21x16"});
  test::write_text(dir + "/color/1.jpg", "not a jpeg");
  test::expect_error([&] { ds.frame(1); }, {"frame 1", "color/1.jpg"});
  std::filesystem::remove_all(dir + "/intrinsic");
  test::expect_error([&] { ScanNetDataset d(dir); }, {"intrinsic"});
}

}  // namespace
}  // namespace higs
