// Grid specs around observed points.
#include <gtest/gtest.h>

#include "slam/mapping/grid_builder.h"

namespace higs {
namespace {

TEST(GridBuilder, CoversThePointsWithAMarginOnTheCoarseLattice) {
  GridBuilderConfig c;  // margin 0.3, levels 0.5 / 0.1
  const auto p = torch::tensor({{0.1f, -1.2f, 0.0f}, {3.9f, 2.05f, 2.6f}});
  const GridSpec s = build_grid_spec(p, c);
  ASSERT_EQ(s.num_levels(), 2);
  EXPECT_EQ(s.total_feature_dim(), 8);
  const Eigen::Vector3d lo(0.1, -1.2, 0.0), hi(3.9, 2.05, 2.6);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(s.bounds_min[i], lo[i] - 0.3 + 1e-9);
    EXPECT_GE(s.bounds_max[i], hi[i] + 0.3 - 1e-9);
    EXPECT_GE(s.bounds_min[i], lo[i] - 0.3 - 0.5 - 1e-6);  // at most one coarse voxel more
    const double q = s.bounds_min[i] / 0.5;
    EXPECT_NEAR(q, std::round(q), 1e-9);
  }
}

TEST(GridBuilder, RejectsEmptyAndHugeInputs) {
  GridBuilderConfig c;
  EXPECT_THROW(build_grid_spec(torch::zeros({0, 3}), c), Error);
  c.max_extent_m = 5;
  EXPECT_THROW(build_grid_spec(torch::tensor({{0.0f, 0.0f, 0.0f}, {100.0f, 0.0f, 0.0f}}), c), Error);
}

TEST(GridBuilder, ConfigRoundTripsAndRejectsUnknownKeys) {
  GridBuilderConfig c;
  c.margin_m = 0.7;
  c.levels = {{0.4, 2, false}};
  const auto back = GridBuilderConfig::from_json(c.to_json(), "grid");
  EXPECT_EQ(back.margin_m, 0.7);
  ASSERT_EQ(back.levels.size(), 1u);
  EXPECT_EQ(back.levels[0].feature_dim, 2);
  EXPECT_THROW(GridBuilderConfig::from_json(Json{{"margn_m", 1.0}}, "grid"), Error);
}

}  // namespace
}  // namespace higs
