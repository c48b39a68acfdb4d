// Feature lifting on a tiny hand-made frame, the feature bank's sampling and
// held-out split, the cosine cost and its gradient, and the VL grid's
// allocation around lifted points.
#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>

#include "core/base/error.h"
#include "models/fields/vl_field.h"
#include "slam/semantics/feature_bank.h"
#include "slam/semantics/feature_lifting.h"
#include "slam/semantics/vl_loss.h"
#include "slam/semantics/vl_mapping.h"

namespace higs {
namespace {

// 8x6 camera looking down +z at a wall 2 m away; left half mask 0, right
// half mask 1, one pixel column without depth, top row without mask.
Frame two_mask_frame() {
  Frame f;
  f.index = 3;
  f.source = "tiny";
  f.camera.width = 8;
  f.camera.height = 6;
  f.camera.fx = f.camera.fy = 4.0;
  f.camera.cx = 3.5;
  f.camera.cy = 2.5;
  f.depth = torch::full({6, 8}, 2.0f);
  f.depth.select(1, 7).zero_();
  f.instance = torch::zeros({6, 8}, torch::kInt32);
  f.instance.slice(1, 4).fill_(1);
  f.instance.select(0, 0).fill_(-1);
  f.instance_features = torch::zeros({2, 5});
  f.instance_features[0][0] = 1.0f;
  f.instance_features[1][3] = 1.0f;
  f.instance_ids = {7, -2};
  f.T_world_sensor(0, 3) = 1.0;  // camera 1 m along x
  return f;
}

TEST(FeatureLifting, EveryMaskPixelWithDepthLandsOnItsObjectWithItsFeature) {
  const Frame f = two_mask_frame();
  check_frame_features(f);
  FeatureLiftingConfig c;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(1);
  const LiftedFeatures l = lift_frame_features(f, f.T_world_sensor, c, gen);
  // 5 rows with masks x (4 + 3 pixels with depth) = 35 points.
  ASSERT_EQ(l.points.size(0), 35);
  EXPECT_TRUE(torch::allclose(l.points.select(1, 2), torch::full({35}, 2.0f)));
  // Back to pixels: u = fx * (x - 1) / z + cx.
  const auto u = (l.points.select(1, 0) - 1.0) * 4.0 / 2.0 + 3.5;
  const auto expected_row = (u > 3.5).to(torch::kInt64);
  EXPECT_TRUE(torch::equal(l.feature_row, expected_row));
  EXPECT_EQ((l.feature_row == 0).sum().item<int64_t>(), 20);
  EXPECT_TRUE(torch::equal(l.features, f.instance_features));
  // Labels follow the masks' instance ids.
  EXPECT_TRUE(torch::equal(l.label, torch::where(expected_row == 0, torch::full_like(l.label, 7),
                                                 torch::full_like(l.label, -2))));
}

TEST(FeatureLifting, SubsamplesPerMaskSoSmallMasksKeepTheirPoints) {
  Frame f = two_mask_frame();
  f.instance.fill_(0);
  f.instance[5][0] = 1;  // a one-pixel object
  FeatureLiftingConfig c;
  c.points_per_mask = 4;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(2);
  const LiftedFeatures l = lift_frame_features(f, f.T_world_sensor, c, gen);
  EXPECT_EQ((l.feature_row == 0).sum().item<int64_t>(), 4);
  EXPECT_EQ((l.feature_row == 1).sum().item<int64_t>(), 1);
}

TEST(FeatureLifting, DenseFeatureMapsLiftPerPixel) {
  Frame f = two_mask_frame();
  f.instance = torch::Tensor();
  f.instance_features = torch::Tensor();
  f.features = torch::arange(6 * 8 * 2, torch::kFloat32).reshape({6, 8, 2});
  FeatureLiftingConfig c;
  c.dense_points_per_frame = 10;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(3);
  const LiftedFeatures l = lift_frame_features(f, f.T_world_sensor, c, gen);
  ASSERT_EQ(l.points.size(0), 10);
  // Each point's feature is its own pixel's: feature / 2 = pixel index.
  const auto u = ((l.points.select(1, 0) - 1.0) * 2.0 + 3.5).round();
  const auto v = (l.points.select(1, 1) * 2.0 + 2.5).round();
  const auto pixel = v * 8 + u;
  EXPECT_TRUE(torch::allclose(l.features.index_select(0, l.feature_row).select(1, 0) / 2, pixel));
}

TEST(FeatureLifting, AFeatureTableThatDoesNotFitIsAnErrorNamingTheFrame) {
  Frame f = two_mask_frame();
  f.instance_features = torch::zeros({1, 5});  // the image names row 1
  try {
    check_frame_features(f);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 3 ('tiny')"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 rows"), std::string::npos) << e.what();
  }
  f = two_mask_frame();
  f.instance_ids = {1};
  EXPECT_THROW(check_frame_features(f), Error);
  f = two_mask_frame();
  f.features = torch::zeros({5, 8, 3});  // wrong height
  f.instance = torch::Tensor();
  EXPECT_THROW(check_frame_features(f), Error);
}

TEST(FeatureBank, SamplesOnlyTheRequestedFramesAndHoldsOutAFraction) {
  FeatureBank bank(0.25, 5);
  for (int k = 0; k < 3; ++k) {
    LiftedFeatures l;
    l.points = torch::full({400, 3}, float(k));
    l.feature_row = torch::zeros({400}, torch::kInt64);
    l.features = torch::full({1, 4}, float(k));
    l.label = torch::full({400}, k, torch::kInt32);
    bank.add_frame(l);
  }
  EXPECT_EQ(bank.num_frames(), 3);
  EXPECT_EQ(bank.num_points() + bank.num_held_out(), 1200);
  EXPECT_NEAR(double(bank.num_held_out()) / 1200.0, 0.25, 0.05);
  auto gen = at::make_generator<at::CPUGeneratorImpl>(0);
  const VlSamples s = bank.sample(torch::tensor({2, 0}, torch::kInt64), 50, gen);
  ASSERT_EQ(s.points.size(0), 100);
  // Points and targets stay paired (frame k: point = feature = k).
  EXPECT_TRUE(torch::equal(s.points.select(1, 0), s.targets.select(1, 0)));
  EXPECT_EQ((s.points.select(1, 0) == 1).sum().item<int64_t>(), 0);
  EXPECT_EQ((s.points.select(1, 0) == 2).sum().item<int64_t>(), 50);
  EXPECT_TRUE(torch::equal(bank.held_out_targets().select(1, 0), bank.held_out_labels().to(torch::kFloat32)));
}

TEST(VlLoss, CosineCostAndItsGradientMatchFiniteDifferences) {
  torch::manual_seed(0);
  auto pred = torch::randn({6, 5}, torch::kFloat64).requires_grad_(true);
  const auto target = torch::randn({6, 5}, torch::kFloat64);
  const auto loss = cosine_feature_loss(pred, target);
  const auto expected = 1 - torch::cosine_similarity(pred, target, 1, 1e-12).mean();
  EXPECT_NEAR(loss.item<double>(), expected.item<double>(), 1e-12);
  const auto g = torch::autograd::grad({loss}, {pred})[0];
  const double h = 1e-6;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 5; ++j) {
      auto p = pred.detach().clone();
      p[i][j] += h;
      const double up = cosine_feature_loss(p, target).item<double>();
      p[i][j] -= 2 * h;
      const double down = cosine_feature_loss(p, target).item<double>();
      EXPECT_NEAR(g[i][j].item<double>(), (up - down) / (2 * h), 1e-7);
    }
  }
  EXPECT_NEAR(cosine_feature_loss(target, target).item<double>(), 0.0, 1e-12);
  EXPECT_EQ(cosine_feature_loss(torch::zeros({0, 5}), torch::zeros({0, 5})).item<double>(), 0.0);
}

TEST(VlMapping, TheGridCoversTheLiftedPointsAndNothingFarFromThem) {
  GridSpec sdf;
  sdf.bounds_min = Eigen::Vector3d(0, 0, 0);
  sdf.bounds_max = Eigen::Vector3d(4, 4, 2);
  VlMappingConfig c;
  const GridSpec spec = vl_grid_spec(sdf, c);
  torch::manual_seed(1);
  const auto pts = torch::rand({300, 3}) * torch::tensor({4.0f, 0.05f, 2.0f}) + torch::tensor({0.0f, 1.0f, 0.0f});
  HierarchicalGrid g = build_vl_grid(spec, pts, c);
  for (int l = 0; l < 2; ++l) EXPECT_TRUE(level_cells_allocated(g, l, pts).all().item<bool>());
  // A plane 1.5 m away (farther than a coarse cell): nothing allocated on the fine level.
  const auto far = pts + torch::tensor({0.0f, 1.5f, 0.0f});
  EXPECT_FALSE(level_cells_allocated(g, 1, far).any().item<bool>());
  // Sparse: a small part of the fine lattice.
  EXPECT_LT(g->num_feature_rows(1), spec.num_vertices(1) / 5);
  EXPECT_EQ(g->level_features(1).size(1), 64);
}

}  // namespace
}  // namespace higs
