#include "slam/tracking/trust_region.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"
#include "core/geometry/lie.h"

namespace higs {
namespace {

TEST(TrustRegion, ZeroInsideTheRadiusLinearOutside) {
  TrustRegionConfig c;
  c.weight = 4.0;
  c.radius_m = 0.1;
  c.rotation_length_m = 2.0;
  // rotation 0.03 rad counts as 0.06 m at L = 2 m; with v = (0.08, 0, 0): 0.1 m.
  auto inside = torch::tensor({{0.03, 0.0, 0.0, 0.08, 0.0, 0.0}}, torch::kFloat64);
  EXPECT_NEAR(pose_deviation(inside, 2.0).item<double>(), 0.1, 1e-12);
  EXPECT_NEAR(trust_region_cost(inside * 0.99, c).item<double>(), 0.0, 1e-15);
  auto outside = torch::tensor({{0.0, 0.0, 0.0, 0.3, 0.4, 0.0}}, torch::kFloat64);  // 0.5 m
  EXPECT_NEAR(trust_region_cost(outside, c).item<double>(), 4.0 * (0.5 - 0.1), 1e-12);
  c.weight = 0;
  EXPECT_EQ(trust_region_cost(outside, c).item<double>(), 0.0);
}

TEST(TrustRegion, GradientMatchesFiniteDifferences) {
  TrustRegionConfig c;
  c.weight = 3.0;
  c.radius_m = 0.02;
  c.rotation_length_m = 1.5;
  auto eps = torch::tensor({{0.02, -0.01, 0.03, 0.05, -0.02, 0.01}, {0.001, 0.0, 0.0, 0.0, 0.001, 0.0}},
                           torch::kFloat64)
                 .requires_grad_(true);
  trust_region_cost(eps, c).backward();
  const auto g = eps.grad().clone();
  const double h = 1e-6;
  for (int b = 0; b < 2; ++b) {
    for (int i = 0; i < 6; ++i) {
      auto e = eps.detach().clone();
      e[b][i] += h;
      const double up = trust_region_cost(e, c).item<double>();
      e[b][i] -= 2 * h;
      const double down = trust_region_cost(e, c).item<double>();
      EXPECT_NEAR(g[b][i].item<double>(), (up - down) / (2 * h), 1e-6) << b << "," << i;
    }
  }
  // Row 1 lies inside the radius: no gradient.
  EXPECT_EQ(g[1].abs().sum().item<double>(), 0.0);
}

TEST(TrustRegion, ZeroCorrectionReproducesThePoseExactly) {
  const auto xi = torch::tensor({{0.3, -0.2, 0.5, 1.0, -2.0, 0.25}}, torch::kFloat64);
  const auto T_hat = se3_exp(xi);
  const auto T = corrected_pose(T_hat, torch::zeros({1, 6}, torch::kFloat64));
  EXPECT_TRUE(torch::equal(T, T_hat));
  // A correction composes on the right: T_hat * Exp(eps).
  const auto eps = torch::tensor({{0.01, 0.02, -0.03, 0.1, 0.0, -0.1}}, torch::kFloat64);
  EXPECT_TRUE(torch::allclose(corrected_pose(T_hat, eps), torch::matmul(T_hat, se3_exp(eps)), 1e-12, 1e-12));
}

TEST(TrustRegion, ConfigRejectsBadValuesNamingTheKey) {
  try {
    TrustRegionConfig::from_json({{"radius_m", -1.0}}, "slam.tracking.trust_region");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slam.tracking.trust_region.radius_m"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TrustRegionConfig::from_json({{"rotation_length", 1.0}}, "tr"), Error);
}

}  // namespace
}  // namespace higs
