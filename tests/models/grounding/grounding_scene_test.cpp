// Map vertices moved onto the surface for the boxes of the grounding
// network's masks: on a sphere field, against the sphere; points too far
// for the steps stay.
#include "models/grounding/grounding_scene.h"

#include <gtest/gtest.h>

#include "support/sdf_fixtures.h"

namespace higs {
namespace {

TEST(GroundingScene, ProjectionToTheSurfaceLandsOnTheSphereAndStepsAtMostTheLimit) {
  const test::Sphere sphere;
  SdfMap map = test::sphere_map(sphere);
  torch::manual_seed(5);
  const int64_t n = 2000;
  const torch::Tensor r = torch::randn({n, 3});
  const torch::Tensor dir = r / r.norm(2, 1, true);
  const torch::Tensor centre = torch::tensor({sphere.center.x(), sphere.center.y(), sphere.center.z()}, torch::kFloat32);
  // Within a voxel of the surface, inside and outside.
  const torch::Tensor radius = float(sphere.radius) + (torch::rand({n, 1}) - 0.5f) * 0.2f;
  const torch::Tensor near = centre + dir * radius;
  const torch::Tensor on = project_to_surface(map.submaps[0].field, near, 0.1);
  const torch::Tensor error = ((on - centre).norm(2, 1) - float(sphere.radius)).abs();
  // The field is the sphere's SDF interpolated trilinearly from 0.1 m vertices.
  EXPECT_LT(error.mean().item<float>(), 0.004f);
  EXPECT_LT(error.max().item<float>(), 0.015f);
  // Points that two steps of 0.1 m cannot bring onto the surface stay.
  const torch::Tensor far = centre + dir.slice(0, 0, 10) * float(sphere.radius + 0.4);
  EXPECT_TRUE(torch::equal(project_to_surface(map.submaps[0].field, far, 0.1), far));
  // With longer steps they reach it.
  const torch::Tensor reached = project_to_surface(map.submaps[0].field, far, 0.5);
  EXPECT_LT(((reached - centre).norm(2, 1) - float(sphere.radius)).abs().max().item<float>(), 0.015f);
}

}  // namespace
}  // namespace higs
