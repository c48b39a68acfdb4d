#include "core/data/synth_folder.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "core/data/open_dataset.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Frames generated from the index: depth, colour, instance ids (with the
// negative background classes) and a feature table that is either shared or
// different per frame.
class MemoryDataset : public Dataset {
 public:
  MemoryDataset(int frames, bool per_frame_features, SensorKind sensor = SensorKind::kRgbd)
      : frames_(frames), per_frame_(per_frame_features), sensor_(sensor) {
    gt_.objects.push_back({3, "chair", "red", {0.1, 0.2, 0.0}, {0.6, 0.7, 0.9}});
    gt_.objects.push_back({7, "table", "blue", {-1.0, -0.5, 0.0}, {0.2, 0.5, 0.75}});
    TriangleMesh m;
    m.vertices = torch::tensor({0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}).reshape({4, 3});
    m.faces = torch::tensor({0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3}, torch::kInt64).reshape({4, 3});
    m.colors = torch::tensor({255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9}, torch::kUInt8).reshape({4, 3});
    gt_.mesh = m;
    for (int i = 0; i < frames; ++i) gt_.T_world_sensor.push_back(test::fixture_pose(i));
  }
  std::string name() const override { return "memory"; }
  int64_t size() const override { return frames_; }
  SensorKind sensor() const override { return sensor_; }
  const GroundTruth* ground_truth() const override { return &gt_; }
  Frame frame(int64_t i) const override {
    Frame f;
    f.index = i;
    f.timestamp_s = 0.1 * static_cast<double>(i) + 0.000125;
    f.sensor = sensor_;
    f.T_world_sensor = gt_.T_world_sensor[static_cast<size_t>(i)];
    if (sensor_ == SensorKind::kLidar) {
      f.points = torch::rand({40, 3}, at::detail::createCPUGenerator(i)) * 10.0;
      return f;
    }
    f.camera = test::fixture_camera(24, 18);
    f.depth = test::fixture_depth(24, 18, static_cast<int>(i));
    f.rgb = test::fixture_rgb(24, 18, static_cast<int>(i));
    f.instance = torch::randint(-4, 9, {18, 24}, at::detail::createCPUGenerator(50 + i), torch::kInt32);
    const int64_t seed = per_frame_ ? 70 + i : 70;
    f.instance_features = torch::randn({9, 768}, at::detail::createCPUGenerator(seed));
    return f;
  }

 private:
  int frames_;
  bool per_frame_;
  SensorKind sensor_;
  GroundTruth gt_;
};

void expect_same_frames(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int64_t i = 0; i < a.size(); ++i) {
    const Frame fa = a.frame(i), fb = b.frame(i);
    EXPECT_NEAR(fa.timestamp_s, fb.timestamp_s, 1e-6);
    EXPECT_LT(test::pose_diff(fa.T_world_sensor, fb.T_world_sensor), 1e-9) << "frame " << i;
    if (a.sensor() == SensorKind::kLidar) {
      EXPECT_TRUE(torch::equal(fa.points, fb.points));
      continue;
    }
    EXPECT_EQ(fb.camera.width, fa.camera.width);
    EXPECT_DOUBLE_EQ(fb.camera.fx, fa.camera.fx);
    EXPECT_DOUBLE_EQ(fb.camera.cy, fa.camera.cy);
    // Depth exactly to the millimetre quantisation.
    EXPECT_TRUE(torch::allclose(fb.depth, test::quantised(fa.depth, 1000.0), 0, 1e-6)) << "frame " << i;
    EXPECT_TRUE(torch::equal(fa.rgb, fb.rgb));
    EXPECT_TRUE(torch::equal(fa.instance, fb.instance));
    EXPECT_TRUE(torch::equal(fa.instance_features, fb.instance_features));
  }
}

TEST(SynthFolder, WriteThenLoadGivesIdenticalFrames) {
  const auto dir = test::temp_dir("synth_folder");
  MemoryDataset ds(4, false);
  SynthFolderContent content;
  content.utterances.scene_seed = 5;
  content.utterances.utterances.push_back({"the red chair next to the table", "next_to", 3, {7}, "train"});
  content.info = {{"seed", 5}};
  write_synth_folder(ds, dir, content);
  EXPECT_TRUE(std::filesystem::exists(dir + "/features.bin"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/features"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/depth/000003.png"));

  SynthFolderDataset back(dir);
  EXPECT_EQ(back.sensor(), SensorKind::kRgbd);
  EXPECT_EQ(back.info()["seed"], 5);
  expect_same_frames(ds, back);
  const GroundTruth* gt = back.ground_truth();
  ASSERT_NE(gt, nullptr);
  ASSERT_EQ(gt->objects.size(), 2u);
  EXPECT_EQ(gt->objects[1].category, "table");
  EXPECT_EQ(gt->objects[1].instance_id, 7);
  EXPECT_DOUBLE_EQ(gt->objects[1].max.z(), 0.75);
  ASSERT_TRUE(gt->mesh.has_value());
  EXPECT_TRUE(torch::equal(gt->mesh->vertices, ds.ground_truth()->mesh->vertices));
  EXPECT_TRUE(torch::equal(gt->mesh->faces, ds.ground_truth()->mesh->faces));
  EXPECT_TRUE(torch::equal(gt->mesh->colors, ds.ground_truth()->mesh->colors));
  ASSERT_EQ(back.utterances().size(), 1u);
  EXPECT_EQ(back.utterances()[0].anchor_ids, std::vector<int>{7});
  EXPECT_EQ(back.utterances()[0].relation, "next_to");
  EXPECT_EQ(back.scene_seed(), 5u);

  // open_dataset finds it both ways.
  EXPECT_EQ(open_dataset("synthdir:" + dir)->size(), 4);
  EXPECT_EQ(open_dataset(dir)->name(), "synthdir");
}

TEST(SynthFolder, PerFrameFeatureTables) {
  const auto dir = test::temp_dir("synth_folder_pf");
  MemoryDataset ds(3, true);
  write_synth_folder(ds, dir);
  EXPECT_FALSE(std::filesystem::exists(dir + "/features.bin"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/features/000000.bin"));  // back-filled
  expect_same_frames(ds, SynthFolderDataset(dir));
}

TEST(SynthFolder, LidarFrames) {
  const auto dir = test::temp_dir("synth_folder_lidar");
  MemoryDataset ds(2, false, SensorKind::kLidar);
  write_synth_folder(ds, dir);
  SynthFolderDataset back(dir);
  EXPECT_EQ(back.sensor(), SensorKind::kLidar);
  expect_same_frames(ds, back);
}

TEST(SynthFolder, FeatureTableFormat) {
  const auto dir = test::temp_dir("synth_feat");
  const auto t = torch::randn({5, 7}, at::detail::createCPUGenerator(1));
  write_feature_table(dir + "/f.bin", t);
  EXPECT_EQ(std::filesystem::file_size(dir + "/f.bin"), 32u + 5 * 7 * 4);
  EXPECT_TRUE(torch::equal(read_feature_table(dir + "/f.bin"), t));
  test::write_text(dir + "/g.bin", std::string(40, 'x'));
  test::expect_error([&] { read_feature_table(dir + "/g.bin"); }, {"g.bin", "HIGSFEAT"});
  auto bytes = std::string(32, '\0');
  std::memcpy(&bytes[0], "HIGSFEAT\x01", 9);
  const int64_t rows = 3, cols = 2;
  std::memcpy(&bytes[16], &rows, 8);
  std::memcpy(&bytes[24], &cols, 8);
  test::write_text(dir + "/h.bin", bytes);
  test::expect_error([&] { read_feature_table(dir + "/h.bin"); }, {"h.bin", "does not match 3x2"});
}

TEST(SynthFolder, RejectsBadFolders) {
  const auto dir = test::temp_dir("synth_folder_bad");
  MemoryDataset ds(3, false);
  write_synth_folder(ds, dir);
  test::write_text(dir + "/poses.txt", "0 0 0 0 0 0 0 1\n");
  test::expect_error([&] { SynthFolderDataset d(dir); }, {"poses.txt", "1 poses", "3 frames"});
  write_synth_folder(ds, dir);
  std::filesystem::remove(dir + "/depth/000001.png");
  SynthFolderDataset d(dir);
  test::expect_error([&] { d.frame(1); }, {"frame 1", "000001.png"});
  test::write_text(dir + "/dataset.json", R"({"format": "higs-synth-folder", "version": 9, "frames": 3})");
  test::expect_error([&] { SynthFolderDataset d2(dir); }, {"dataset.json", "version 9"});
  test::expect_error([&] { SynthFolderDataset d3(dir + "/nowhere"); }, {"nowhere", "dataset.json"});
}

}  // namespace
}  // namespace higs
