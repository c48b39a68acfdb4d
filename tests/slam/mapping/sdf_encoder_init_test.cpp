// Learned initialisation: residual channels (Eq. 14-16), pooling against a
// slow per-sample reference, the level recursion, and the three mapping
// variants of Table 7 on a tiny room.
#include "slam/mapping/sdf_encoder_init.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/grid/grid_allocation.h"
#include "slam/mapping/local_mapper.h"
#include "support/test_decoders.h"
#include "support/room_fixtures.h"

namespace higs {
namespace {

TEST(SdfEncoderInit, ResidualChannelsFollowEq14To16) {
  SdfLossConfig loss;  // truncation 0.3, lower bound 0
  const auto h = torch::tensor({0.05f, -0.1f, 0.9f, 0.2f, -0.2f});
  const auto b = torch::tensor({0.10f, 0.20f, 0.50f, 0.80f, 1.00f});
  const auto r = sdf_residual_channels(h, b, loss);
  const auto expected = torch::tensor({{-0.05f, 0.0f, 0.0f},    // near: h - b
                                       {-0.30f, 0.0f, 0.0f},    // near
                                       {0.0f, 0.40f, 0.0f},     // free, above the upper bound
                                       {0.0f, 0.0f, 0.0f},      // free, inside the bounds
                                       {0.0f, 0.0f, 0.20f}});   // free, below the lower bound
  EXPECT_TRUE(torch::allclose(r, expected, 1e-6, 1e-6)) << r;
}

TEST(SdfEncoderInit, PoolingMatchesAPerSampleReference) {
  const GridSpec spec = GridSpec::default_sdf({0, 0, 0}, {2.0, 1.5, 1.0});
  torch::manual_seed(3);
  const auto points = torch::rand({500, 3}) * torch::tensor({2.4f, 1.8f, 1.2f}) - 0.2f;  // some outside
  const auto ch = torch::randn({500, 3});
  const int level = 1;
  const auto pooled = pool_to_level(points, ch, spec, level);
  const auto r = spec.resolution(level);
  ASSERT_EQ(pooled.sizes(), (std::vector<int64_t>{4, r[0], r[1], r[2]}));
  auto sum = torch::zeros({3, r[0], r[1], r[2]}, torch::kFloat64);
  auto count = torch::zeros({r[0], r[1], r[2]}, torch::kFloat64);
  const double v = spec.levels[level].voxel_size_m;
  for (int64_t i = 0; i < 500; ++i) {
    int64_t ijk[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      ijk[a] = std::llround(points[i][a].item<double>() / v);
      inside = inside && ijk[a] >= 0 && ijk[a] < r[a];
    }
    if (!inside) continue;
    count[ijk[0]][ijk[1]][ijk[2]] += 1;
    for (int c = 0; c < 3; ++c) sum[c][ijk[0]][ijk[1]][ijk[2]] += ch[i][c].item<double>();
  }
  const auto mean = sum / count.clamp_min(1);
  EXPECT_TRUE(torch::allclose(pooled.slice(0, 0, 3).to(torch::kFloat64), mean, 1e-5, 1e-5));
  EXPECT_TRUE(torch::equal(pooled[3], (count > 0).to(torch::kFloat32)));
}

RayBank tiny_bank() { return test::synth_room_bank(6, 5, 48, 36); }

std::vector<SdfEncoder> untrained_encoders() {
  torch::manual_seed(4);
  return {SdfEncoder(), SdfEncoder()};
}

TEST(SdfEncoderInit, EncodesEveryLevelCoarseToFine) {
  const RayBank bank = tiny_bank();
  LocalMappingConfig c;
  const GridSpec spec = build_grid_spec(bank.surface_points(20000), c.grid);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1);
  const SdfSamples s = encoder_samples(bank, c, gen);
  EXPECT_GE(s.num_rays, c.min_rays_per_epoch);  // 5 frames, yet one epoch's worth of rays
  SdfDecoder d = test::mean_decoder();
  auto enc = untrained_encoders();
  const auto f = encode_sdf_levels(spec, d, enc, s, c.loss);
  ASSERT_EQ(f.size(), 2u);
  for (int l = 0; l < 2; ++l) {
    EXPECT_EQ(f[l].sizes(), (std::vector<int64_t>{spec.num_vertices(l), 4}));
    EXPECT_FALSE(f[l].requires_grad());
  }
  // Level 1 sees the residuals left by level 0: same as encoding it by hand.
  const auto f1 = encode_sdf_level(1, spec, {f[0]}, d, enc[1], s, c.loss);
  EXPECT_TRUE(torch::allclose(f1, f[1], 1e-6, 1e-6));
  std::vector<SdfEncoder> one{enc[0]};
  EXPECT_THROW(encode_sdf_levels(spec, d, one, s, c.loss), Error);
}

TEST(SdfEncoderInit, MappingVariants) {
  const RayBank bank = tiny_bank();
  LocalMappingConfig c;
  c.epochs = 2;
  c.min_rays_per_epoch = 0;
  c.initialisation = "full";
  EXPECT_THROW(map_local(bank, test::mean_decoder(), c), Error);  // no encoders
  std::vector<int> seen;
  const auto r = map_local(bank, test::mean_decoder(), c, untrained_encoders(),
                           [&](int done, const SdfField&) { seen.push_back(done); });
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2}));
  EXPECT_GT(r.timings.encoder_s, 0.0);

  // no-ed: a new decoder, trained with the features, frozen afterwards.
  c.initialisation = "no-ed";
  SdfDecoder pre = test::mean_decoder();
  const auto r2 = map_local(bank, pre, c);
  SdfField field = r2.field;
  const auto& w_new = field->decoder()->layers()[0]->weight;
  EXPECT_FALSE(torch::equal(w_new, pre->layers()[0]->weight));
  EXPECT_FALSE(w_new.requires_grad());
  EXPECT_EQ(r2.epoch_loss.size(), 2u);
  EXPECT_THROW(LocalMappingConfig::from_json({{"initialisation", "encoder"}}, "map.mapping"), Error);
}

TEST(SdfEncoderInit, ASparseLevelKeepsTheDensePredictionAtItsStoredVertices) {
  const RayBank bank = tiny_bank();
  LocalMappingConfig c;
  c.epochs = 0;  // the encoders' features as they come
  c.min_rays_per_epoch = 0;
  c.initialisation = "full";
  c.grid.levels[1].sparse = false;
  const auto dense = map_local(bank, test::mean_decoder(), c, untrained_encoders());
  c.grid.levels[1].sparse = true;
  const auto sparse = map_local(bank, test::mean_decoder(), c, untrained_encoders());
  const auto& g = sparse.field->grid();
  const auto ids = stored_vertex_ids(g->level_index(1));
  ASSERT_GT(ids.size(0), 0);
  EXPECT_TRUE(torch::equal(g->level_features(1), dense.field->grid()->level_features(1).index_select(0, ids)));
  EXPECT_TRUE(torch::equal(g->level_features(0), dense.field->grid()->level_features(0)));
}

}  // namespace
}  // namespace higs
