// Joint SDF + VL mapping on a tiny synthetic room with features: one
// optimiser step covers both costs, the VL cost falls and the decoded field
// moves towards the held-out lifted features.
#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>

#include "core/base/error.h"
#include "core/data/synth_dataset.h"
#include "core/grid/grid_query.h"
#include "slam/semantics/vl_encoder_init.h"
#include "slam/mapping/local_mapper.h"
#include "slam/semantics/vl_loss.h"
#include "support/test_decoders.h"

namespace higs {
namespace {

TEST(JointMapping, OneStepCoversBothCostsAndTheVlFieldLearns) {
  SynthDatasetConfig sc;
  sc.seed = 4;
  sc.frames = 6;
  sc.utterances = false;
  sc.render.width = 64;
  sc.render.height = 48;
  const SynthDataset ds(sc);
  LocalMappingConfig c;
  c.initialisation = "no-e";
  c.epochs = 12;
  c.frames_per_batch = 2;
  c.min_rays_per_epoch = 0;
  c.vl.learning_rate = 0.02;
  RayBank bank(c.sampling.min_depth_m, c.sampling.max_depth_m);
  FeatureBank features(0.2, 1);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(0);
  for (int64_t i = 0; i < ds.size(); ++i) {
    const Frame f = ds.frame(i);
    bank.add_frame(f);
    features.add_frame(lift_frame_features(f, f.T_world_sensor, c.vl.lifting, gen));
  }
  ASSERT_GT(features.num_held_out(), 50);
  VlDecoder vl_decoder = load_vl_decoder(std::string(HIGS_SOURCE_DIR) + "/weights/vl_decoder.pt");
  LocalMappingResult r = map_local(bank, test::mean_decoder(), c, {}, {}, {&features, vl_decoder, {}, {}});
  ASSERT_TRUE(r.vl_grid);
  ASSERT_EQ(r.epoch_extra.size(), 12u);
  EXPECT_LT(r.epoch_extra.back(), 0.7 * r.epoch_extra.front());
  EXPECT_GT(r.timings.extra_s, 0.0);
  // The frozen decoder did not move; the VL grid is sparse and allocated.
  EXPECT_FALSE(r.vl_decoder->parameters()[0].requires_grad());
  EXPECT_GT(r.vl_grid->num_feature_rows(1), 0);
  EXPECT_LT(r.vl_grid->num_feature_rows(1), r.vl_grid->spec().num_vertices(1));
  // Held-out points: closer to the lifted features than the start (the same
  // run with 0 epochs).
  LocalMappingConfig c0 = c;
  c0.epochs = 0;
  LocalMappingResult r0 = map_local(bank, test::mean_decoder(), c0, {}, {}, {&features, vl_decoder, {}, {}});
  torch::NoGradGuard no_grad;
  auto held_cos = [&](LocalMappingResult& m) {
    const auto pred = m.vl_decoder->forward(m.vl_grid->query(features.held_out_points()));
    return cosine_similarity_rows(pred, features.held_out_targets()).mean().item<double>();
  };
  const double before = held_cos(r0), after = held_cos(r);
  EXPECT_GT(after, before + 0.1) << "before " << before << " after " << after;
  // SDF half still mapped: the loss went down.
  EXPECT_LT(r.epoch_loss.back(), r.epoch_loss.front());
}

}  // namespace
}  // namespace higs

namespace higs {
namespace {

// The shipped VL decoder and encoders, on a room no network was trained on.
TEST(VlEncoderInit, ShippedEncodersBeatZeroFeaturesOnAHeldOutRoom) {
  const std::string weights = std::string(HIGS_SOURCE_DIR) + "/weights";
  VlDecoder decoder = load_vl_decoder(weights + "/vl_decoder.pt");
  std::vector<VlEncoder> encoders = load_vl_encoders(weights, 2);
  SynthDatasetConfig sc;
  sc.seed = 7;
  sc.frames = 12;
  sc.utterances = false;
  sc.render.width = 160;
  sc.render.height = 120;
  const SynthDataset ds(sc);
  VlMappingConfig vc;
  FeatureBank bank(0.2, 3);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1);
  for (int64_t i = 0; i < ds.size(); ++i) {
    const Frame f = ds.frame(i);
    bank.add_frame(lift_frame_features(f, f.T_world_sensor, vc.lifting, gen));
  }
  GridBuilderConfig gb;
  gb.levels = vc.levels;
  HierarchicalGrid grid = build_vl_grid(build_grid_spec(bank.points(), gb), bank.points(), vc);
  torch::NoGradGuard no_grad;
  const VlEncoding e = encode_vl_levels(grid, decoder, encoders, bank.points(), bank.targets());
  ASSERT_EQ(e.features.size(), 2u);
  EXPECT_EQ(e.features[1].size(0), grid->num_feature_rows(1));
  // The per-mask table with its rows (as mapping passes them) gives the same features.
  const VlEncoding t =
      encode_vl_levels(grid, decoder, encoders, bank.points(), bank.feature_table(), true, bank.target_rows());
  for (size_t l = 0; l < 2; ++l) {
    EXPECT_LT((t.features[l] - e.features[l]).abs().max().item<float>(), 1e-4f) << l;
    EXPECT_NEAR(t.costs[l].item<double>(), e.costs[l].item<double>(), 1e-5) << l;
  }
  std::vector<torch::Tensor> index{grid->level_index(0), grid->level_index(1)};
  auto held_cos = [&](const std::vector<torch::Tensor>& f) {
    const auto pred = decoder->forward(grid_query(bank.held_out_points(), grid->spec(), f, index));
    return cosine_similarity_rows(pred, bank.held_out_targets()).mean().item<double>();
  };
  const double zero = held_cos({torch::zeros_like(e.features[0]), torch::zeros_like(e.features[1])});
  const double coarse = held_cos({e.features[0], torch::zeros_like(e.features[1])});
  const double both = held_cos(e.features);
  EXPECT_GT(coarse, zero + 0.1) << zero << " " << coarse << " " << both;
  EXPECT_GT(both, coarse) << zero << " " << coarse << " " << both;
  // One encoder for a two-level grid is an error naming the counts.
  std::vector<VlEncoder> one{encoders[0]};
  EXPECT_THROW(encode_vl_levels(grid, decoder, one, bank.points(), bank.targets()), Error);
}

}  // namespace
}  // namespace higs
