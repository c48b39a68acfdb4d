// Decoder pre-training on two tiny rooms: the library loop with checkpoints
// and resume, and the higs_train command writing weights + sidecar.
#include <gtest/gtest.h>

#include "models/decoders/vl_decoder.h"

#include <filesystem>

#include "core/base/config.h"
#include "models/decoders/sdf_decoder.h"
#include "support/test_util.h"
#include "train/decoder/decoder_training.h"

namespace higs {
namespace {

DecoderTrainingConfig tiny_decoder_config() {
  DecoderTrainingConfig c;
  c.num_scenes = 2;
  c.frames_per_scene = 3;
  c.width = 32;
  c.height = 24;
  c.epochs = 2;
  c.coarse_only_epochs = 1;
  c.frames_per_batch = 2;
  c.sampling.rays_per_frame = 50;
  return c;
}

TEST(DecoderTraining, TrainsCheckpointsAndResumes) {
  const std::string dir = test::temp_dir("decoder_training");
  const std::string ckpt = dir + "/dec.ckpt";
  DecoderTrainingConfig c = tiny_decoder_config();
  const auto a = train_sdf_decoder(c, ckpt, false);
  ASSERT_EQ(a.epoch_loss.size(), 2u);
  EXPECT_EQ(a.epochs_done, 2);
  EXPECT_TRUE(std::filesystem::exists(ckpt));
  for (double l : a.epoch_loss) EXPECT_TRUE(std::isfinite(l));

  c.epochs = 3;
  const auto b = train_sdf_decoder(c, ckpt, true);
  EXPECT_EQ(b.resumed_from_epoch, 2);
  EXPECT_EQ(b.epochs_done, 3);
  ASSERT_EQ(b.epoch_loss.size(), 3u);
  EXPECT_DOUBLE_EQ(b.epoch_loss[0], a.epoch_loss[0]);

  // A checkpoint of other rooms is refused.
  c.first_seed = 2000;
  EXPECT_THROW(train_sdf_decoder(c, ckpt, true), Error);
}

TEST(DecoderTraining, RejectsEvaluationSeeds) {
  DecoderTrainingConfig c = tiny_decoder_config();
  c.train_seeds = {5, 1000};
  EXPECT_THROW(c.validate("train_decoder"), Error);
}

TEST(DecoderTrainingCli, WritesWeightsAndSidecarAndResumes) {
  const std::string dir = test::temp_dir("train_decoder_cli");
  const std::string out = dir + "/sdf_decoder.pt";
  const std::string common = test::bin("higs_train") + " --quiet decoder --feature sdf --out " + out +
                             " --set train_decoder.num_scenes=2 --set train_decoder.frames_per_scene=2"
                             " --set train_decoder.width=32 --set train_decoder.height=24"
                             " --set train_decoder.coarse_only_epochs=1"
                             " --set train_decoder.sampling.rays_per_frame=40";
  auto r = test::run_command(common + " --epochs 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(out));
  const Json side = load_json_file(dir + "/sdf_decoder.json");
  EXPECT_EQ(side["final_metrics"]["epochs"], 2);
  EXPECT_EQ(side["data"]["train_seeds"], Json({1000, 1001}));
  EXPECT_TRUE(side.contains("git_commit"));
  EXPECT_NE(side["command"].get<std::string>().find("decoder"), std::string::npos);
  EXPECT_NO_THROW(load_sdf_decoder(out));

  r = test::run_command(common + " --epochs 3 --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json side2 = load_json_file(dir + "/sdf_decoder.json");
  EXPECT_EQ(side2["final_metrics"]["epochs"], 3);
  EXPECT_EQ(side2["resumed_from_epoch"], 2);
  EXPECT_EQ(side2["loss_history"].size(), 3u);

  r = test::run_command(test::bin("higs_train") + " decoder --feature rgb --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("not a decoder"), std::string::npos) << r.output;
}

// higs_train decoder --feature vl on tiny rooms (3 frames of 64x48, a
// 32-wide decoder), writing OUT; `extra` adds flags.
test::CommandResult run_tiny_vl_decoder_training(const std::string& out, const std::string& extra) {
  const std::string tiny =
      " --set train_vl_decoder.frames_per_scene=3 --set train_vl_decoder.width=64 --set train_vl_decoder.height=48"
      " --set train_vl_decoder.points_per_scene=256 --set train_vl_decoder.decoder.hidden_dims=[32]";
  return test::run_command(test::bin("higs_train") + " --quiet decoder --feature vl --out " + out + tiny + extra);
}

// The VL decoder on two tiny rooms in two chunks: weights, a sidecar with the
// per-chunk held-out cosine similarity, and --resume after the last chunk.
TEST(DecoderTrainingCli, VlDecoderStreamsChunksAndResumes) {
  const std::string dir = test::temp_dir("train_vl_decoder_cli");
  const std::string out = dir + "/vl_decoder.pt";
  const std::string chunks = " --set train_vl_decoder.num_scenes=2 --set train_vl_decoder.scenes_per_chunk=1";
  auto r = run_tiny_vl_decoder_training(out, " --epochs 3" + chunks);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json side = load_json_file(dir + "/vl_decoder.json");
  EXPECT_EQ(side["final_metrics"]["chunks"], 2);
  ASSERT_EQ(side["chunk_held_out_cos_sim"].size(), 2u);
  EXPECT_TRUE(side["chunk_held_out_cos_sim"][1].is_number());
  EXPECT_EQ(side["data"]["train_seeds"], Json({2000, 2001}));
  VlDecoder d = load_vl_decoder(out);
  EXPECT_EQ(d->config().hidden_dims, std::vector<int>{32});
  // Resuming a finished run trains no further chunk and keeps the history.
  r = run_tiny_vl_decoder_training(out, " --epochs 3 --resume" + chunks);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json side2 = load_json_file(dir + "/vl_decoder.json");
  EXPECT_EQ(side2["resumed_from_chunk"], 2);
  EXPECT_EQ(side2["chunk_held_out_cos_sim"], side["chunk_held_out_cos_sim"]);
}

// The optional contrastive term trains too and is recorded in the sidecar.
TEST(DecoderTrainingCli, VlDecoderTrainsWithTheContrastiveTerm) {
  const std::string dir = test::temp_dir("train_vl_decoder_contrastive");
  const std::string out = dir + "/vl_decoder.pt";
  const std::string one_room = " --set train_vl_decoder.num_scenes=1 --set train_vl_decoder.contrastive_weight=0.5";
  auto r = run_tiny_vl_decoder_training(out, " --epochs 3" + one_room);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json side = load_json_file(dir + "/vl_decoder.json");
  EXPECT_EQ(side["config"]["contrastive_weight"], 0.5);
  EXPECT_TRUE(side["final_metrics"]["held_out_cos_sim"].is_number());
  r = run_tiny_vl_decoder_training(out, " --epochs 1 --set train_vl_decoder.contrastive_temperature=0" + one_room);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("contrastive_temperature"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace higs
