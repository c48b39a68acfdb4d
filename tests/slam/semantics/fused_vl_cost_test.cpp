// Fused VL cost: value and feature gradient against the autograd path
// (cosine_feature_loss of the decoder's output) in double and float, with
// and without the decoder's linear skip, the Gram form at a zero feature
// row, and its errors.
#include "slam/semantics/fused_vl_cost.h"

#include <gtest/gtest.h>

#include <torch/csrc/autograd/autograd.h>

#include "core/base/error.h"
#include "slam/semantics/vl_loss.h"

namespace higs {
namespace {

VlDecoder frozen_vl_decoder(const VlDecoderConfig& c, torch::Dtype dtype) {
  VlDecoder d(c);
  d->to(dtype);
  for (auto& p : d->parameters()) p.set_requires_grad(false);
  return d;
}

TEST(FusedVlCost, MatchesTheAutogradCostAndGradient) {
  torch::manual_seed(0);
  VlDecoderConfig c;
  c.input_dim = 12;
  c.hidden_dims = {16, 24};
  c.output_dim = 20;
  for (const bool skip : {false, true})
  for (const auto dtype : {torch::kFloat64, torch::kFloat32}) {
    c.linear_skip = skip;
    const double tol = dtype == torch::kFloat64 ? 1e-12 : 2e-5;
    VlDecoder d = frozen_vl_decoder(c, dtype);
    const torch::Tensor table = torch::randn({7, 20}, dtype) * 3;
    const FusedVlCost fused(*d, table);
    const FusedVlCost per_step(*d, table, /*precompute_rows=*/3);  // W^T y per step
    const torch::Tensor rows = torch::randint(0, 7, {50}, torch::kInt64);
    torch::Tensor f = torch::randn({50, 12}, dtype);
    f[3].zero_();  // a zero feature row still has a (bias-driven) prediction
    const torch::Tensor fa = f.clone().requires_grad_(true), fb = f.clone().requires_grad_(true);
    const torch::Tensor expected = cosine_feature_loss(d->forward(fa), table.index_select(0, rows));
    const torch::Tensor got = fused(fb, rows);
    EXPECT_NEAR(got.item<double>(), expected.item<double>(), tol);
    const auto ga = torch::autograd::grad({expected * 2.5}, {fa})[0];
    const auto gb = torch::autograd::grad({got * 2.5}, {fb})[0];
    EXPECT_LT((ga - gb).abs().max().item<double>(), tol * (1 + ga.abs().max().item<double>())) << dtype << skip;
    const torch::Tensor fc = f.clone().requires_grad_(true);
    const torch::Tensor got_per_step = per_step(fc, rows);
    EXPECT_NEAR(got_per_step.item<double>(), expected.item<double>(), tol);
    const auto gc = torch::autograd::grad({got_per_step * 2.5}, {fc})[0];
    EXPECT_LT((ga - gc).abs().max().item<double>(), tol * (1 + ga.abs().max().item<double>())) << dtype;
  }
}

TEST(FusedVlCost, AgreesWithFiniteDifferencesInDouble) {
  torch::manual_seed(1);
  VlDecoderConfig c;
  c.input_dim = 6;
  c.hidden_dims = {8};
  c.output_dim = 5;
  for (const bool skip : {false, true}) {
  c.linear_skip = skip;
  VlDecoder d = frozen_vl_decoder(c, torch::kFloat64);
  const torch::Tensor table = torch::randn({3, 5}, torch::kFloat64);
  const FusedVlCost fused(*d, table);
  const torch::Tensor rows = torch::tensor({0, 2, 1, 2}, torch::kInt64);
  const torch::Tensor f = torch::randn({4, 6}, torch::kFloat64).requires_grad_(true);
  const auto g = torch::autograd::grad({fused(f, rows)}, {f})[0];
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 6; ++j) {
      auto p = f.detach().clone();
      p[i][j] += h;
      const double up = fused(p, rows).item<double>();
      p[i][j] -= 2 * h;
      const double down = fused(p, rows).item<double>();
      EXPECT_NEAR(g[i][j].item<double>(), (up - down) / (2 * h), 1e-7) << skip;
    }
  }
  }
}

TEST(FusedVlCost, RefusesATrainableDecoderAndBadRows) {
  VlDecoderConfig c;
  c.input_dim = 4;
  c.hidden_dims = {8};
  c.output_dim = 6;
  VlDecoder trainable(c);
  EXPECT_THROW(FusedVlCost(*trainable, torch::randn({2, 6})), Error);
  VlDecoder d = frozen_vl_decoder(c, torch::kFloat32);
  EXPECT_THROW(FusedVlCost(*d, torch::randn({2, 5})), c10::Error);
  const FusedVlCost fused(*d, torch::randn({2, 6}));
  EXPECT_THROW(fused(torch::randn({3, 4}), torch::tensor({0, 1, 2}, torch::kInt64)), c10::Error);
  EXPECT_THROW(fused(torch::randn({3, 4}), torch::tensor({0, 1}, torch::kInt64)), c10::Error);
  EXPECT_EQ(fused(torch::zeros({0, 4}), torch::zeros({0}, torch::kInt64)).item<double>(), 0.0);
}

}  // namespace
}  // namespace higs
