// The candidates' comparison features: against a per-element reference in
// double precision, and what they say about the nearest and the farthest
// candidate.
#include "models/grounding/candidate_comparison.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace higs {
namespace {

TEST(CandidateComparison, MatchesTheReferenceAndMarksTheNearestAndFarthestCandidate) {
  torch::manual_seed(3);
  const int64_t b = 2, m = 5, k = 3;
  torch::Tensor look = torch::randn({b, m}, torch::kFloat64) * 3;
  look[0][4] = -1e4;  // a learned fill-up query: no vertex, no weight
  const torch::Tensor offset = torch::randn({b, m, k, 3}, torch::kFloat64) * 0.4;
  const torch::Tensor distance = torch::rand({b, m, k}, torch::kFloat64);
  const torch::Tensor got = candidate_comparison(look, offset, distance);
  ASSERT_EQ(got.size(2), comparison_width(k));
  const int64_t nq = 2 * k + k * (k - 1) / 2;
  const double tau = kCandidateTemperature;
  for (int64_t bi = 0; bi < b; ++bi) {
    // Per-candidate quantities, one by one.
    std::vector<std::vector<double>> q(static_cast<size_t>(m));
    std::vector<double> w(static_cast<size_t>(m));
    double wsum = 0, best = -1e300;
    for (int64_t i = 0; i < m; ++i) best = std::max(best, look[bi][i].item<double>());
    for (int64_t i = 0; i < m; ++i) {
      w[size_t(i)] = std::exp(look[bi][i].item<double>() - best);
      wsum += w[size_t(i)];
      for (int64_t c = 0; c < k; ++c) q[size_t(i)].push_back(distance[bi][i][c].item<double>());
      for (int64_t c = 0; c < k; ++c) q[size_t(i)].push_back(offset[bi][i][c].norm().item<double>());
      for (int64_t c = 0; c < k; ++c) {
        for (int64_t d = c + 1; d < k; ++d) {
          q[size_t(i)].push_back((0.5 * (offset[bi][i][c] + offset[bi][i][d])).norm().item<double>());
        }
      }
    }
    for (auto& x : w) x /= wsum;
    for (int64_t j = 0; j < nq; ++j) {
      double mean = 0, smin = 0, smax = 0;
      for (int64_t i = 0; i < m; ++i) {
        const double v = q[size_t(i)][size_t(j)];
        mean += w[size_t(i)] * v;
        smin += w[size_t(i)] * std::exp(-v / tau);
        smax += w[size_t(i)] * std::exp(v / tau);
      }
      smin = -tau * std::log(smin);
      smax = tau * std::log(smax);
      for (int64_t i = 0; i < m; ++i) {
        const double v = q[size_t(i)][size_t(j)];
        EXPECT_NEAR(got[bi][i][j].item<double>(), 5 * (v - mean), 1e-9);
        EXPECT_NEAR(got[bi][i][nq + j].item<double>(), 5 * (v - smin), 1e-9);
        EXPECT_NEAR(got[bi][i][2 * nq + j].item<double>(), 5 * (smax - v), 1e-9);
      }
    }
    for (int64_t i = 0; i < m; ++i) {
      const double rel = std::max((look[bi][i].item<double>() - best) / 10.0, -2.0);
      EXPECT_NEAR(got[bi][i][3 * nq].item<double>(), rel, 1e-9);
    }
  }
}

TEST(CandidateComparison, TheSoftMinimumIsTheNearestOfTheTargetLookingCandidates) {
  // Two chairs (look 8) at distances 0.3 and 0.8 from the anchor, a table
  // (look 0) at 0.1 and a fill-up query (no look) at 0.05.
  const torch::Tensor look = torch::tensor({{8.0, 8.0, 0.0, -1e4}}, torch::kFloat64);
  const torch::Tensor distance = torch::tensor({0.3, 0.8, 0.1, 0.05}, torch::kFloat64).view({1, 4, 1});
  const torch::Tensor offset = torch::zeros({1, 4, 1, 3}, torch::kFloat64);
  const torch::Tensor f = candidate_comparison(look, offset, distance);
  const int64_t nq = 2;  // distance, centre distance (one channel, no pairs)
  // q - softmin: the nearer chair's gap is within tau log 2 of 0, the
  // farther one's is 0.5 above it; the table and the fill-up do not pull
  // the minimum down to themselves.
  const double tol = 1.5 * 5 * kCandidateTemperature * std::log(2.0);
  EXPECT_LE(std::abs(f[0][0][nq].item<double>()), tol);
  EXPECT_NEAR(f[0][1][nq].item<double>(), 5 * 0.5, tol);
  EXPECT_LT(f[0][2][nq].item<double>(), 0);
  // softmax - q: the farther chair is the maximum.
  EXPECT_LE(std::abs(f[0][1][2 * nq].item<double>()), tol);
  EXPECT_NEAR(f[0][0][2 * nq].item<double>(), 5 * 0.5, tol);
  // look relative to the best: 0 for both chairs, -0.8 for the table, -2 for the fill-up.
  EXPECT_NEAR(f[0][0][3 * nq].item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(f[0][2][3 * nq].item<double>(), -0.8, 1e-12);
  EXPECT_NEAR(f[0][3][3 * nq].item<double>(), -2.0, 1e-12);
}

}  // namespace
}  // namespace higs
