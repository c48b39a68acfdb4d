#include "slam/alignment/submap_overlap.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "support/sdf_fixtures.h"

namespace higs {
namespace {

Eigen::Matrix4d pose(double yaw_deg, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

TEST(SubmapOverlap, OrientedBoxesIntersectOnlyWhenTheyDo) {
  const GridSpec unit = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  EXPECT_TRUE(submap_boxes_intersect(unit, I, unit, I));
  EXPECT_TRUE(submap_boxes_intersect(unit, I, unit, pose(0, {1.0, 0, 0})));  // touching faces
  EXPECT_FALSE(submap_boxes_intersect(unit, I, unit, pose(0, {1.01, 0, 0})));
  // The unit box turned 45 deg about its centre and moved diagonally: its
  // axis-aligned hull overlaps [0,1]^3, the box itself does not.
  const GridSpec centred = GridSpec::default_sdf({-0.5, -0.5, 0}, {0.5, 0.5, 1});
  EXPECT_FALSE(submap_boxes_intersect(unit, I, centred, pose(45, {1.45, 1.45, 0})));
  EXPECT_TRUE(submap_boxes_intersect(unit, I, centred, pose(45, {1.3, 1.3, 0})));
  // Above it.
  EXPECT_FALSE(submap_boxes_intersect(unit, I, centred, pose(30, {0.5, 0.5, 2.2})));
}

TEST(SubmapOverlap, ObservedVerticesLieInObservedSpace) {
  const SdfMap map = test::sphere_map({}, 0.0);  // observed where x <= 0
  for (int level : {0, 1}) {
    const auto v = observed_level_vertices(map.submaps[0], level);
    ASSERT_GT(v.size(0), 0) << level;
    EXPECT_LE(v.select(1, 0).max().item<double>(), 1e-9) << level;
    EXPECT_TRUE(observed_by(map.submaps[0], v).all().item<bool>());
  }
  // Without an observed grid the whole box counts.
  const SdfMap all = test::sphere_map();
  EXPECT_EQ(observed_level_vertices(all.submaps[0], 0).size(0), 5 * 5 * 5);
  // The margin shrinks the box.
  const auto p = torch::tensor({{0.95, 0.0, 0.0}, {0.5, 0.0, 0.0}}, torch::kFloat64);
  const auto m = observed_by(all.submaps[0], p, 0.1);
  EXPECT_FALSE(m[0].item<bool>());
  EXPECT_TRUE(m[1].item<bool>());
}

TEST(SubmapOverlap, SurfacePointsLieOnTheZeroLevelSet) {
  const test::Sphere sphere;
  const SdfMap map = test::sphere_map(sphere);
  const auto p = submap_surface_points(map.submaps[0], 0, 0);
  ASSERT_GT(p.size(0), 100);
  const auto c = torch::tensor({sphere.center.x(), sphere.center.y(), sphere.center.z()}, torch::kFloat64);
  const auto r = (p - c).norm(2, 1);
  // The trilinear field's zero set lies within ~h^2 / (8 r) = 2.5 mm of the
  // sphere; one Newton step along the interpolated gradient adds a little.
  EXPECT_LT((r - sphere.radius).abs().mean().item<double>(), 0.003);
  EXPECT_LT((r - sphere.radius).abs().max().item<double>(), 0.01);
  EXPECT_EQ(submap_surface_points(map.submaps[0], 50, 1).size(0), 50);
}

TEST(SubmapOverlap, SurfacePointsStayNearTheirVerticesWhereTheFieldIsFlat) {
  // h = 1e-4 * sphere_sdf + 0.01: |h| < half a voxel everywhere, so every
  // observed vertex used to qualify, but its zero set lies 100 m away and a
  // Newton step h / |grad h| threw the points there. They must be dropped.
  const test::Sphere sphere;
  SdfMap map = test::sphere_map(sphere);
  SdfDecoder flat(SdfDecoderConfig{});
  {
    torch::NoGradGuard no_grad;
    for (auto& q : flat->parameters()) q.zero_();
    flat->layers()[0]->weight[0][4] = 1e-4;  // fine level, feature 0 = the sphere's SDF
    flat->layers()[0]->bias[0] = 1.0;
    flat->layers()[1]->weight[0][0] = 1.0;
    flat->layers()[1]->bias[0] = -0.99;
  }
  const auto& f = map.submaps[0].field;
  map.submaps[0].field = SdfField(f->grid(), flat, f->T_world_submap());
  EXPECT_EQ(submap_surface_points(map.submaps[0], 0, 0).size(0), 0);
}

}  // namespace
}  // namespace higs
