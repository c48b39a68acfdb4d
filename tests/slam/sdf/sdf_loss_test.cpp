// The SDF cost (Eq. 4-7) on hand-computed cases.
#include <gtest/gtest.h>

#include <cmath>

#include "slam/sdf/sdf_loss.h"

namespace higs {
namespace {

TEST(SdfLoss, HandComputedCases) {
  SdfLossConfig c;  // trunc 0.3, w_sdf 5.4, beta 5
  // near surface (b = 0): 5.4 * 0.1; behind the surface (b = -0.05): 5.4 * 0.05;
  // free space (b = 1): inside the bounds -> 0; below the lower bound 0 ->
  // exp(5 * 0.1) - 1; above the upper bound -> 1.5 - 1.
  const auto pred = torch::tensor({0.1, 0.0, 0.5, -0.1, 1.5}, torch::kFloat64);
  const auto bound = torch::tensor({0.0, -0.05, 1.0, 1.0, 1.0}, torch::kFloat64);
  const auto l = sdf_loss(pred, bound, c);
  const double near = 5.4 * 0.1 + 5.4 * 0.05;
  const double free = 0.0 + (std::exp(0.5) - 1.0) + 0.5;
  EXPECT_NEAR(l.near_surface.item<double>(), near / 5, 1e-12);
  EXPECT_NEAR(l.free_space.item<double>(), free / 5, 1e-12);
  EXPECT_NEAR(l.total.item<double>(), (near + free) / 5, 1e-12);
}

TEST(SdfLoss, TruncationSplitsNearAndFree) {
  SdfLossConfig c;
  c.truncation_m = 0.5;
  // b = 0.4 is near surface under a 0.5 m band: |h - b| counts.
  auto l = sdf_loss(torch::tensor({0.2}), torch::tensor({0.4}), c);
  EXPECT_NEAR(l.total.item<double>(), 5.4 * 0.2, 1e-6);
  c.truncation_m = 0.3;  // now free space, h inside [0, b]: no cost
  l = sdf_loss(torch::tensor({0.2}), torch::tensor({0.4}), c);
  EXPECT_NEAR(l.total.item<double>(), 0.0, 1e-7);
}

TEST(SdfLoss, GradientsPushTowardsTheBounds) {
  SdfLossConfig c;
  auto pred = torch::tensor({0.1, -0.2, 2.0}, torch::kFloat64).requires_grad_(true);
  const auto bound = torch::tensor({0.0, 1.0, 1.0}, torch::kFloat64);
  sdf_loss(pred, bound, c).total.backward();
  const auto g = pred.grad();
  EXPECT_NEAR(g[0].item<double>(), 5.4 / 3, 1e-12);                  // too high near surface
  EXPECT_NEAR(g[1].item<double>(), -5.0 * std::exp(1.0) / 3, 1e-12);  // below 0 in free space
  EXPECT_NEAR(g[2].item<double>(), 1.0 / 3, 1e-12);                  // above the upper bound
}

TEST(SdfLoss, WeightsComeFromTheConfig) {
  SdfLossConfig c;
  c.surface_weight = 2.0;
  c.free_space_weight = 3.0;
  const auto l = sdf_loss(torch::tensor({0.1, 2.0}, torch::kFloat64),
                          torch::tensor({0.0, 1.0}, torch::kFloat64), c);
  EXPECT_NEAR(l.total.item<double>(), (2.0 * 0.1 + 3.0 * 1.0) / 2, 1e-12);
}

}  // namespace
}  // namespace higs
