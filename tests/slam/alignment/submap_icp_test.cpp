#include "slam/alignment/submap_icp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/base/error.h"

namespace higs {
namespace {

// A corner of a room (floor, two walls) with a box on the floor: enough
// structure to pin all six degrees of freedom.
Eigen::Matrix3Xf corner_cloud(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 3.0f), b(0.0f, 0.5f);
  Eigen::Matrix3Xf p(3, 8000);
  for (int i = 0; i < p.cols(); ++i) {
    const int face = i % 5;
    if (face == 0) p.col(i) << u(rng), u(rng), 0.0f;
    if (face == 1) p.col(i) << 0.0f, u(rng), u(rng);
    if (face == 2) p.col(i) << u(rng), 0.0f, u(rng);
    if (face == 3) p.col(i) << 1.0f + b(rng), 1.0f + b(rng), 0.5f;
    if (face == 4) p.col(i) << 1.5f, 1.0f + b(rng), b(rng);
  }
  return p;
}

TEST(SubmapIcp, RecoversPerturbedSubmapPosesAndKeepsTheFirst) {
  const Eigen::Matrix3Xf world = corner_cloud(1);
  std::vector<Eigen::Matrix4d> truth(3, Eigen::Matrix4d::Identity());
  truth[1].topRightCorner<3, 1>() << 0.5, 0.2, 0.0;
  truth[2].topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Matrix3Xf> clouds;
  std::vector<Eigen::Matrix4d> start;
  for (size_t s = 0; s < 3; ++s) {
    const Eigen::Matrix4d inv = truth[s].inverse();
    clouds.push_back((inv.topLeftCorner<3, 3>().cast<float>() * world).colwise() +
                     inv.topRightCorner<3, 1>().cast<float>());
    Eigen::Matrix4d D = Eigen::Matrix4d::Identity();
    if (s > 0) {
      D.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 1, 1).normalized()).toRotationMatrix();
      D.topRightCorner<3, 1>() << 0.05, -0.04, 0.03;
    }
    start.push_back(truth[s] * D);
  }
  IcpConfig c;
  c.method = "point-to-plane";
  c.voxel_m = 0.05;
  c.max_correspondence_m = 0.3;
  c.max_iterations = 100;
  const SubmapIcpResult r = align_submaps_icp(clouds, start, c);
  EXPECT_EQ((r.aligned[0] - start[0]).norm(), 0.0);
  for (size_t s = 1; s < 3; ++s) {
    EXPECT_TRUE(r.converged[s]) << s;
    EXPECT_LT((r.aligned[s].topRightCorner<3, 1>() - truth[s].topRightCorner<3, 1>()).norm(), 0.01) << s;
  }
  EXPECT_THROW(align_submaps_icp(clouds, {start[0]}, c), Error);
}

}  // namespace
}  // namespace higs
