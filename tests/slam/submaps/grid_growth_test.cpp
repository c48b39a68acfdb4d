#include "slam/submaps/grid_growth.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "slam/sdf/observed_grid.h"

namespace higs {
namespace {

torch::Tensor points_in(const GridSpec& s, int64_t n) {
  torch::manual_seed(5);
  const auto lo = torch::tensor({s.bounds_min.x(), s.bounds_min.y(), s.bounds_min.z()});
  const auto hi = torch::tensor({s.bounds_max.x(), s.bounds_max.y(), s.bounds_max.z()});
  return (lo + torch::rand({n, 3}, torch::kFloat64) * (hi - lo)).to(torch::kFloat32);
}

TEST(GridGrowth, GrownSpecSnapsToTheCoarseLattice) {
  const GridSpec s = GridSpec::default_sdf({0, 0, 0}, {2, 2, 1});
  EXPECT_EQ(grown_spec(s, {0.2, 0.2, 0.2}, {1.8, 1.9, 0.9}), s);
  const GridSpec g = grown_spec(s, {-0.2, 0.5, 0.5}, {2.7, 1.0, 1.0});
  EXPECT_DOUBLE_EQ(g.bounds_min.x(), -0.5);
  EXPECT_DOUBLE_EQ(g.bounds_max.x(), 3.0);
  EXPECT_DOUBLE_EQ(g.bounds_min.y(), 0.0);
  EXPECT_TRUE(spec_contains(g, {-0.2, 0.5, 0.5}, {2.7, 1.0, 1.0}));
}

TEST(GridGrowth, TheFieldInsideTheOldBoxIsUnchanged) {
  GridSpec s = GridSpec::default_sdf({0, 0, 0}, {2, 1.5, 1});
  s.levels[1].sparse = true;
  GridInitConfig init;
  init.std = 0.3;
  init.grow_std = 0.3;
  torch::manual_seed(1);
  HierarchicalGrid grid(s, init);
  grid->allocate_near(points_in(s, 30), 0.2);
  ASSERT_GT(grid->num_feature_rows(1), 0);
  const GridSpec g = grown_spec(s, {-0.6, -0.1, 0.0}, {2.2, 1.5, 2.1});
  const HierarchicalGrid big = grow_grid(grid, g, init);
  EXPECT_EQ(big->spec(), g);
  EXPECT_EQ(big->num_feature_rows(1), grid->num_feature_rows(1));
  const auto p = points_in(s, 2000);
  torch::NoGradGuard no_grad;
  const auto diff = (big->query(p) - grid->query(p)).abs();
  // Float rounding only: the cell coordinates are computed from other origins.
  EXPECT_LT(diff.max().item<double>(), 1e-5) << std::get<0>(diff.max(0));
  // New space of the sparse level starts unallocated.
  EXPECT_EQ(big->level_index(1).select(2, big->level_index(1).size(2) - 1).max().item<int>(), -1);
}

TEST(GridGrowth, MisalignedBoundsAreRefused) {
  const GridSpec s = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  HierarchicalGrid grid(s);
  GridSpec bad = GridSpec::default_sdf({-0.25, 0, 0}, {1, 1, 1});
  EXPECT_THROW(grow_grid(grid, bad, GridInitConfig{}), Error);
}

TEST(GridGrowth, ObservedMarksMoveWithTheBounds) {
  const GridSpec s = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  ObservedGridBuilder b(s, 0.1);
  b.add(torch::tensor({{0.55f, 0.55f, 0.55f}}));
  const double marked = b.fraction_observed() * double(b.spec().num_vertices(0));
  EXPECT_NEAR(marked, 8.0, 1e-6);  // the 8 corners of one cell
  const GridSpec g = grown_spec(s, {-1.0, 0, 0}, {1, 1, 1});
  b.regrid(g);
  EXPECT_EQ(b.spec().bounds_min, g.bounds_min);
  const auto obs = b.build();
  const auto v = obs->query(torch::tensor({{0.55f, 0.55f, 0.55f}, {-0.45f, 0.55f, 0.55f}}));
  EXPECT_NEAR(v[0][0].item<double>(), 1.0, 1e-6);
  EXPECT_NEAR(v[1][0].item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(b.fraction_observed() * double(b.spec().num_vertices(0)), marked, 1e-6);
  // The cell lookup agrees: the marked cell and nothing else (nor outside).
  const auto hit = b.visited(torch::tensor({{0.52f, 0.58f, 0.51f}, {0.45f, 0.55f, 0.55f}, {5.0f, 0.5f, 0.5f}}));
  EXPECT_TRUE(hit[0].item<bool>());
  EXPECT_FALSE(hit[1].item<bool>());
  EXPECT_FALSE(hit[2].item<bool>());
}

}  // namespace
}  // namespace higs
