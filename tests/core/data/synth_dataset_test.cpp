#include "core/data/synth_dataset.h"

#include <gtest/gtest.h>

#include "support/dataset_fixtures.h"
#include "core/data/open_dataset.h"
#include "core/data/synth_folder.h"
#include "support/test_util.h"

namespace higs {
namespace {

SynthDatasetConfig small_config(uint64_t seed, int64_t frames) {
  SynthDatasetConfig c;
  c.seed = seed;
  c.frames = frames;
  c.render.width = 64;
  c.render.height = 48;
  return c;
}

TEST(SynthDataset, RendersFramesOnDemandWithFeaturesAndGroundTruth) {
  const SynthDataset ds(small_config(3, 4));
  ASSERT_EQ(ds.size(), 4);
  EXPECT_EQ(ds.sensor(), SensorKind::kRgbd);
  const GroundTruth* gt = ds.ground_truth();
  ASSERT_NE(gt, nullptr);
  EXPECT_EQ(gt->T_world_sensor.size(), 4u);
  ASSERT_TRUE(gt->mesh.has_value());
  EXPECT_GT(gt->mesh->num_faces(), 0);
  EXPECT_EQ(gt->objects.size(), ds.scene().objects.size());
  EXPECT_GE(gt->objects.size(), 8u);
  for (int64_t i = 0; i < ds.size(); ++i) {
    torch::Tensor ids;
    std::vector<int> rows;
    const Frame f = ds.frame(i, &ids, &rows);
    EXPECT_EQ(f.depth.sizes(), (std::vector<int64_t>{48, 64}));
    EXPECT_EQ(f.rgb.sizes(), (std::vector<int64_t>{48, 64, 3}));
    EXPECT_EQ(f.camera.width, 64);
    EXPECT_GT((f.depth > 0).to(torch::kFloat).mean().item<float>(), 0.5f);
    const int64_t k = f.instance_features.size(0);
    EXPECT_EQ(f.instance_features.size(1), 768);
    EXPECT_EQ(static_cast<int64_t>(rows.size()), k);
    EXPECT_GE(f.instance.min().item<int>(), -1);
    EXPECT_LT(f.instance.max().item<int>(), k);
    // Row r of the table belongs to scene id rows[r] wherever instance == r.
    const auto row_ids = torch::tensor(rows, torch::kInt32);
    const auto hit = f.instance >= 0;
    EXPECT_TRUE(torch::equal(row_ids.index({f.instance.index({hit}).to(torch::kLong)}), ids.index({hit})));
    EXPECT_LT(test::pose_diff(f.T_world_sensor, gt->T_world_sensor[static_cast<size_t>(i)]), 1e-12);
  }
  // Deterministic: the same seed renders the same bytes, another seed differs.
  const Frame a = ds.frame(2), b = SynthDataset(small_config(3, 4)).frame(2);
  EXPECT_TRUE(torch::equal(a.depth, b.depth));
  EXPECT_TRUE(torch::equal(a.instance_features, b.instance_features));
  EXPECT_FALSE(torch::equal(a.depth, SynthDataset(small_config(4, 4)).frame(2).depth));
  test::expect_error([&] { ds.frame(4); }, {"frame index 4", "4 frames"});
}

TEST(SynthDataset, WithoutFeaturesInstanceHoldsSceneIds) {
  auto c = small_config(5, 2);
  c.features = false;
  c.utterances = false;
  const SynthDataset ds(c);
  const Frame f = ds.frame(0);
  EXPECT_FALSE(f.instance_features.defined());
  EXPECT_LE(f.instance.min().item<int>(), -2);  // wall / floor / ceiling ids
  EXPECT_TRUE(ds.utterances().utterances.empty());
}

TEST(SynthDataset, WrittenFolderLoadsIdentically) {
  const SynthDataset ds(small_config(7, 3));
  const auto dir = test::temp_dir("synth_ds_folder");
  SynthFolderContent content;
  content.utterances = ds.utterances();
  content.info = ds.config().to_json();
  write_synth_folder(ds, dir, content);
  const SynthFolderDataset back(dir);
  ASSERT_EQ(back.size(), 3);
  for (int64_t i = 0; i < 3; ++i) {
    torch::Tensor ids;
    const Frame a = ds.frame(i, &ids, nullptr), b = back.frame(i);
    // The renderer quantises depth to millimetres, so the PNG round trip is exact.
    EXPECT_TRUE(torch::allclose(b.depth, test::quantised(a.depth, 1000.0), 0, 1e-6));
    EXPECT_LE((a.depth - b.depth).abs().max().item<float>(), 1e-6f);
    EXPECT_TRUE(torch::equal(a.rgb, b.rgb));
    EXPECT_TRUE(torch::equal(a.instance, b.instance));
    EXPECT_TRUE(torch::equal(a.instance_features, b.instance_features));
    EXPECT_TRUE(torch::equal(back.scene_ids(i), ids));
    EXPECT_LT(test::pose_diff(a.T_world_sensor, b.T_world_sensor), 1e-9);
    EXPECT_NEAR(a.timestamp_s, b.timestamp_s, 1e-6);
  }
  EXPECT_EQ(back.ground_truth()->objects.size(), ds.ground_truth()->objects.size());
  EXPECT_EQ(back.ground_truth()->mesh->num_faces(), ds.ground_truth()->mesh->num_faces());
  EXPECT_EQ(back.utterances().size(), ds.utterances().utterances.size());
  EXPECT_EQ(back.info()["seed"], 7);
}

TEST(SynthDataset, ConfigAndSpec) {
  const auto c = small_config(9, 12);
  const auto back = SynthDatasetConfig::from_json(c.to_json(), "synth");
  EXPECT_EQ(back.to_json(), c.to_json());
  test::expect_error([] { SynthDatasetConfig::from_json(Json{{"framez", 3}}, "synth"); }, {"synth.framez"});
  test::expect_error([] { SynthDatasetConfig::from_json(Json{{"frames", 0}}, "synth"); }, {"synth.frames"});
  auto ds = open_dataset("synth:2:3");
  EXPECT_EQ(ds->name(), "synth");
  EXPECT_EQ(ds->size(), 3);
  EXPECT_EQ(open_dataset("synth:2")->size(), 100);
  test::expect_error([] { open_dataset("synth:x"); }, {"SEED", "synth:SEED[:FRAMES]"});
  test::expect_error([] { open_dataset("synth:1:0"); }, {"FRAMES"});
}

}  // namespace
}  // namespace higs
