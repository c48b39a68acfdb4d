#include "models/baselines/isdf_mlp.h"

#include <gtest/gtest.h>

#include <cmath>

namespace higs {
namespace {

TEST(IsdfMlp, DefaultShapesMatchTheIsdfNetwork) {
  torch::manual_seed(0);
  IsdfMlp net;
  EXPECT_EQ(net->encoding_dim(), 3 + 2 * 21 * 6);  // 255, as iSDF's embedding
  ASSERT_EQ(net->hidden().size(), 4u);
  EXPECT_EQ(net->hidden()[0]->weight.size(1), 255);
  EXPECT_EQ(net->hidden()[1]->weight.size(1), 256);
  EXPECT_EQ(net->hidden()[2]->weight.size(1), 256 + 255);  // skip concatenation
  EXPECT_EQ(net->hidden()[3]->weight.size(1), 256);
  const torch::Tensor p = torch::rand({17, 3}) * 4.0;
  const torch::Tensor sdf = net->forward(p);
  EXPECT_EQ(sdf.sizes(), (std::vector<int64_t>{17}));
  EXPECT_TRUE(torch::isfinite(sdf).all().item<bool>());
  EXPECT_EQ(net->encode(p).sizes(), (std::vector<int64_t>{17, 255}));
}

TEST(IsdfMlp, IcosahedronDirectionsAreTwentyOneDistinctUnitVectors) {
  const torch::Tensor d = icosahedron_directions().to(torch::kFloat64);
  ASSERT_EQ(d.sizes(), (std::vector<int64_t>{21, 3}));
  EXPECT_LT((d.norm(2, 1) - 1).abs().max().item<double>(), 1e-6);
  // No two directions parallel or antiparallel.
  const torch::Tensor cos = torch::matmul(d, d.t()).abs() - torch::eye(21, torch::kFloat64);
  EXPECT_LT(cos.max().item<double>(), 0.99);
  // The icosahedron vertex (0, 1, phi) / |.| is one of them (up to sign).
  const double phi = 0.5 * (1 + std::sqrt(5.0)), n = std::sqrt(1 + phi * phi);
  const torch::Tensor v = torch::tensor({0.0, 1.0 / n, phi / n}, torch::kFloat64);
  EXPECT_NEAR(torch::matmul(d, v).abs().max().item<double>(), 1.0, 1e-6);
}

TEST(IsdfMlp, EncodingMatchesHandComputedValues) {
  IsdfMlpConfig c;
  c.directions = "axes";
  c.num_frequencies = 2;
  c.scale_input = 0.5;
  IsdfMlp net(c, Eigen::Vector3d(1, 0, 0));
  // x' = ((3, 1, 0) - (1, 0, 0)) * 0.5 = (1, 0.5, 0); bands 1, 2.
  const torch::Tensor e = net->encode(torch::tensor({{3.0f, 1.0f, 0.0f}}));
  const std::vector<double> xb{1, 2, 0.5, 1, 0, 0};
  std::vector<double> expected{1, 0.5, 0};
  for (double a : xb) expected.push_back(std::sin(a));
  for (double a : xb) expected.push_back(std::cos(a));
  ASSERT_EQ(e.size(1), static_cast<int64_t>(expected.size()));
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(e[0][i].item<float>(), expected[i], 1e-6) << i;
  }
  // Icosahedral encoding: sin of the first direction's projection at band 1.
  IsdfMlp ico(IsdfMlpConfig{}, Eigen::Vector3d::Zero());
  const torch::Tensor p = torch::tensor({{0.7f, -1.3f, 2.1f}});
  const torch::Tensor d0 = icosahedron_directions()[0];
  const double proj = (p[0] * d0).sum().item<double>() * IsdfMlpConfig{}.scale_input;
  EXPECT_NEAR(ico->encode(p)[0][3].item<float>(), std::sin(proj), 1e-6);
  EXPECT_NEAR(ico->encode(p)[0][3 + 21 * 6].item<float>(), std::cos(proj), 1e-6);
}

TEST(IsdfMlp, GradientsWithRespectToPointsAndWeightsAreFinite) {
  torch::manual_seed(1);
  IsdfMlp net(IsdfMlpConfig{}, Eigen::Vector3d(1, 2, 0.5));
  const torch::Tensor p = (torch::rand({64, 3}) * 5.0).requires_grad_(true);
  const torch::Tensor sdf = net->forward(p);
  const torch::Tensor g = torch::autograd::grad({sdf.sum()}, {p}, {}, true, true)[0];
  EXPECT_EQ(g.sizes(), p.sizes());
  EXPECT_TRUE(torch::isfinite(g).all().item<bool>());
  EXPECT_GT(g.abs().sum().item<float>(), 0.0f);
  // An SDF term plus a second-order (Eikonal) term through Softplus.
  (sdf.abs().mean() + (g.norm(2, 1) - 1).abs().mean()).backward();
  for (const auto& w : net->parameters()) {
    ASSERT_TRUE(w.grad().defined());
    EXPECT_TRUE(torch::isfinite(w.grad()).all().item<bool>());
  }
}

TEST(IsdfMlp, ConfigRoundTripAndValidation) {
  const IsdfMlpConfig c = IsdfMlpConfig::from_json(Json{{"hidden_dim", 32}}, "isdf");
  EXPECT_EQ(c.hidden_dim, 32);
  EXPECT_EQ(IsdfMlpConfig::from_json(c.to_json(), "isdf").to_json(), c.to_json());
  EXPECT_THROW(IsdfMlpConfig::from_json(Json{{"hidden", 32}}, "isdf"), Error);
  EXPECT_THROW(IsdfMlpConfig::from_json(Json{{"skip_layer", 4}}, "isdf"), Error);
  EXPECT_THROW(IsdfMlpConfig::from_json(Json{{"directions", "cube"}}, "isdf"), Error);
  IsdfMlpConfig no_skip;
  no_skip.skip_layer = -1;
  IsdfMlp net(no_skip);
  EXPECT_EQ(net->hidden()[2]->weight.size(1), 256);
}

}  // namespace
}  // namespace higs
