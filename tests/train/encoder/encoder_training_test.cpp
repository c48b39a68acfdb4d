// Encoder pre-training on two tiny rooms: the level-by-level loop with
// checkpoints and resume, the command writing weights and sidecars, and, with
// the shipped weights, the encoders beating zero initialisation on a
// held-out room.
#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>

#include <filesystem>

#include "core/base/config.h"
#include "core/data/synth_dataset.h"
#include "core/grid/grid_query.h"
#include "models/encoders/sdf_encoder.h"
#include "slam/mapping/local_mapper.h"
#include "slam/mapping/sdf_encoder_init.h"
#include "support/test_decoders.h"
#include "support/test_util.h"
#include "train/encoder/encoder_training.h"

namespace higs {
namespace {

EncoderTrainingConfig tiny_encoder_config() {
  EncoderTrainingConfig c;
  c.num_scenes = 2;
  c.frames_per_scene = 3;
  c.width = 32;
  c.height = 24;
  c.epochs_per_level = 2;
  c.encoder_rays = 600;
  c.loss_samples = 4000;
  c.checkpoint_every = 1;
  return c;
}

TEST(EncoderTraining, TrainsLevelByLevelCheckpointsAndResumes) {
  const std::string dir = test::temp_dir("encoder_training");
  const std::string ckpt = dir + "/enc.ckpt";
  EncoderTrainingConfig c = tiny_encoder_config();
  const auto a = train_sdf_encoders(c, test::mean_decoder(), ckpt, false);
  ASSERT_EQ(a.encoders.size(), 2u);
  ASSERT_EQ(a.epoch_loss.size(), 2u);
  for (const auto& level : a.epoch_loss) {
    ASSERT_EQ(level.size(), 2u);
    for (double l : level) EXPECT_TRUE(std::isfinite(l));
  }
  for (double z : a.zero_init_loss) EXPECT_TRUE(std::isfinite(z));
  EXPECT_TRUE(std::filesystem::exists(ckpt));

  // Resuming a finished run trains nothing more and keeps the history.
  c.epochs_per_level = 3;
  const auto b = train_sdf_encoders(c, test::mean_decoder(), ckpt, true);
  EXPECT_EQ(b.resumed_level, 2);
  EXPECT_EQ(b.epoch_loss[0], a.epoch_loss[0]);
  EXPECT_EQ(b.epoch_loss[1], a.epoch_loss[1]);
  c.first_seed = 3000;
  EXPECT_THROW(train_sdf_encoders(c, test::mean_decoder(), ckpt, true), Error);
  c = tiny_encoder_config();
  c.train_seeds = {7, 1000};
  EXPECT_THROW(c.validate("train_encoder"), Error);
}

TEST(EncoderTraining, PerturbedPosesStayRotations) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(0);
  const auto R = torch::eye(3).expand({50, 3, 3}).contiguous();
  const auto t = torch::zeros({50, 3});
  const auto [R2, t2] = perturb_poses(R, t, 1.0 * M_PI / 180.0, 0.01, gen);
  const auto RtR = torch::matmul(R2.transpose(1, 2), R2);
  EXPECT_TRUE(torch::allclose(RtR, R, 1e-5, 1e-5));
  const double std_t = t2.std().item<double>();
  EXPECT_NEAR(std_t, 0.01, 0.003);
}

TEST(EncoderTrainingCli, WritesWeightsAndSidecars) {
  const std::string dir = test::temp_dir("train_encoder_cli");
  SdfDecoder d;
  save_sdf_decoder(dir + "/dec.pt", d);
  const std::string cmd = test::bin("higs_train") + " --quiet encoder --feature sdf --out-dir " + dir +
                          " --decoder " + dir + "/dec.pt --epochs 1"
                          " --set train_encoder.num_scenes=2 --set train_encoder.frames_per_scene=2"
                          " --set train_encoder.width=32 --set train_encoder.height=24"
                          " --set train_encoder.encoder_rays=400 --set train_encoder.loss_samples=2000";
  const auto r = test::run_command(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int k = 1; k <= 2; ++k) {
    const std::string stem = dir + "/sdf_encoder_l" + std::to_string(k);
    EXPECT_NO_THROW(load_sdf_encoder(stem + ".pt"));
    const Json side = load_json_file(stem + ".json");
    EXPECT_EQ(side["level"], k - 1);
    EXPECT_EQ(side["final_metrics"]["epochs"], 1);
    EXPECT_EQ(side["data"]["train_seeds"], Json({1000, 1001}));
    EXPECT_TRUE(side.contains("git_commit"));
  }
  const auto bad = test::run_command(test::bin("higs_train") + " --quiet encoder --feature rgb --out-dir " + dir);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("not an encoder"), std::string::npos) << bad.output;
}

// The VL encoders on two tiny rooms: weights for both levels, sidecars with
// the held-out cosine similarity next to zero features, and a checkpoint.
TEST(EncoderTrainingCli, VlEncodersWriteWeightsAndSidecars) {
  const std::string dir = test::temp_dir("train_vl_encoder_cli");
  const auto r = test::run_command(
      test::bin("higs_train") + " --quiet encoder --feature vl --out-dir " + dir + " --epochs 1" +
      " --set train_vl_encoder.num_scenes=2 --set train_vl_encoder.frames_per_scene=3"
      " --set train_vl_encoder.width=64 --set train_vl_encoder.height=48 --set train_vl_encoder.points_per_room=256");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (int k = 1; k <= 2; ++k) {
    const std::string base = dir + "/vl_encoder_l" + std::to_string(k);
    ASSERT_TRUE(std::filesystem::exists(base + ".pt"));
    const Json side = load_json_file(base + ".json");
    EXPECT_EQ(side["final_metrics"]["epochs"], 1);
    EXPECT_TRUE(side["final_metrics"]["held_out_cos_sim_zero_features"].is_number());
    EXPECT_EQ(side["data"]["train_seeds"], Json({2000, 2001}));
    EXPECT_EQ(side["decoder"]["file"].get<std::string>().find("vl_decoder.pt") != std::string::npos, true);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/vl_encoder.ckpt"));
}

// With the shipped encoders: on a held-out room the level-0 prediction
// leaves a lower mapping cost than zero features.
TEST(EncoderTraining, ShippedEncodersBeatZeroInitOnAHeldOutRoom) {
  const std::string w = std::string(HIGS_SOURCE_DIR) + "/weights";
  if (!std::filesystem::exists(w + "/sdf_encoder_l1.pt")) GTEST_SKIP() << "no shipped encoder weights in " << w;
  SdfDecoder d = load_sdf_decoder(w + "/sdf_decoder.pt");
  std::vector<SdfEncoder> enc{load_sdf_encoder(w + "/sdf_encoder_l1.pt"), load_sdf_encoder(w + "/sdf_encoder_l2.pt")};
  SynthDatasetConfig sc;
  sc.seed = 2;
  sc.frames = 40;
  sc.features = false;
  sc.utterances = false;
  const SynthDataset ds(sc);
  LocalMappingConfig c;
  c.grid.levels[1].sparse = false;  // the encoders' whole-lattice output, queried as it comes
  RayBank bank(c.sampling.min_depth_m, c.sampling.max_depth_m);
  for (int64_t i = 0; i < ds.size(); ++i) bank.add_frame(ds.frame(i));
  const GridSpec spec = build_grid_spec(bank.surface_points(c.grid.max_points), c.grid);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(5);
  const SdfSamples s = encoder_samples(bank, c, gen);
  torch::NoGradGuard no_grad;
  const auto f = encode_sdf_levels(spec, d, enc, s, c.loss);
  const std::vector<torch::Tensor> no_index(2);
  const auto cost = [&](const std::vector<torch::Tensor>& feats) {
    return sdf_loss(d->forward(grid_query(s.points, spec, feats, no_index)), s.bound, c.loss).total.item<double>();
  };
  const double zero = cost(zero_level_features(spec)), encoded = cost(f);
  EXPECT_LT(encoded, zero) << "encoded " << encoded << " vs zero " << zero;
}

}  // namespace
}  // namespace higs
