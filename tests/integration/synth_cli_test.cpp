// higs_infer synth on a tiny scene, run as a user would run it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "core/base/config.h"
#include "core/data/synth_dataset.h"
#include "core/data/synth_folder.h"
#include "core/data/dataset_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

using test::bin;
using test::run_command;
namespace fs = std::filesystem;

const char* kSmall = " --set synth.render.width=48 --set synth.render.height=32";

TEST(SynthCli, WritesADatasetFolder) {
  const auto dir = test::temp_dir("synth_cli") + "/scene";
  const auto r = run_command(bin("higs_infer") + " synth --seed 2 --frames 3 --out " + dir + kSmall + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"dataset.json", "intrinsics.json", "poses.txt", "objects.json", "mesh.ply",
                        "utterances.json", "preview.png", "config.json", "depth/000002.png",
                        "rgb/000002.png", "instance/000002.png", "labels/000002.png",
                        "features/000002.bin"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }
  const Json meta = load_json_file(dir + "/dataset.json");
  EXPECT_EQ(meta["frames"], 3);
  EXPECT_EQ(meta["features"], "per_frame");
  EXPECT_EQ(meta["feature_dim"], 768);
  EXPECT_EQ(read_number_rows(dir + "/poses.txt").size(), 3u);
  EXPECT_EQ(load_json_file(dir + "/intrinsics.json")["width"], 48);
  EXPECT_GE(load_json_file(dir + "/objects.json").size(), 8u);
  // The effective config records the flags and the --set values.
  const Json cfg = load_json_file(dir + "/config.json");
  EXPECT_EQ(cfg["synth"]["seed"], 2);
  EXPECT_EQ(cfg["synth"]["frames"], 3);
  EXPECT_EQ(cfg["synth"]["render"]["height"], 32);
  // Preview: rows depth / colour / instance, one column per frame.
  const cv::Mat preview = cv::imread(dir + "/preview.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(preview.rows, 3 * 32);
  EXPECT_EQ(preview.cols, 3 * 48);

  // The folder holds exactly what the in-memory dataset renders.
  const SynthDataset ds(SynthDatasetConfig::from_json(cfg["synth"], "synth"));
  const SynthFolderDataset back(dir);
  ASSERT_EQ(back.size(), 3);
  for (int64_t i = 0; i < 3; ++i) {
    const Frame a = ds.frame(i), b = back.frame(i);
    EXPECT_LE((a.depth - b.depth).abs().max().item<float>(), 1e-6f) << i;
    EXPECT_TRUE(torch::equal(a.rgb, b.rgb)) << i;
    EXPECT_TRUE(torch::equal(a.instance, b.instance)) << i;
    EXPECT_TRUE(torch::equal(a.instance_features, b.instance_features)) << i;
  }
}

TEST(SynthCli, ConfigFileAndErrors) {
  const auto root = test::temp_dir("synth_cli_cfg");
  std::ofstream(root + "/c.json") << R"({"synth": {"seed": 4, "frames": 2, "features": false,
    "render": {"width": 40, "height": 30}}})";
  const auto r = run_command(bin("higs_infer") + " synth --config " + root + "/c.json --out " +
                             root + "/out --preview-frames 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json meta = load_json_file(root + "/out/dataset.json");
  EXPECT_EQ(meta["frames"], 2);
  EXPECT_EQ(meta["features"], "none");
  EXPECT_EQ(cv::imread(root + "/out/preview.png").cols, 40);

  const auto missing = run_command(bin("higs_infer") + " synth --seed 1");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("--out"), std::string::npos) << missing.output;
  const auto bad_key = run_command(bin("higs_infer") + " synth --out " + root + "/x --set synth.colour=1");
  EXPECT_NE(bad_key.exit_code, 0);
  EXPECT_NE(bad_key.output.find("synth.colour"), std::string::npos) << bad_key.output;
  const auto bad_frames = run_command(bin("higs_infer") + " synth --out " + root + "/x --frames 0");
  EXPECT_NE(bad_frames.exit_code, 0);
}

}  // namespace
}  // namespace higs
