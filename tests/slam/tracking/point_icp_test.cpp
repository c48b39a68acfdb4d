#include "slam/tracking/point_icp.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>

#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"
#include "core/geometry/trajectory_metrics.h"
#include "core/io/ply_io.h"
#include "support/test_util.h"

namespace higs {
namespace {

Eigen::Matrix3Xf cloud(const TriangleMesh& m) { return to_eigen_points(m.vertices).cast<float>(); }

Eigen::Matrix4d read_matrix(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix4d T;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) in >> T(i, j);
  return T;
}

// A synthetic scene: three orthogonal planes (a room corner) and a box, so
// every degree of freedom is constrained.
Eigen::Matrix3Xf corner_cloud() {
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) {
      const float a = 0.05f * i, b = 0.05f * j;
      p.push_back({a, b, 0.0f});
      p.push_back({a, 0.0f, b});
      p.push_back({0.0f, a, b});
    }
  }
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) p.push_back({0.8f + 0.03f * i, 0.8f + 0.03f * j, 0.3f});
  Eigen::Matrix3Xf out(3, p.size());
  for (size_t i = 0; i < p.size(); ++i) out.col(Eigen::Index(i)) = p[i];
  return out;
}

TEST(PointIcp, BothMethodsRecoverASyntheticMotion) {
  const Eigen::Matrix3Xf target = corner_cloud();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 0.5, 0.8).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() << 0.04, -0.03, 0.02;
  // source = T^-1 target, so target = T source.
  const Eigen::Matrix3Xf source =
      ((T.inverse().topLeftCorner<3, 3>() * target.cast<double>()).colwise() + T.inverse().topRightCorner<3, 1>())
          .cast<float>();
  for (const char* method : {"gicp", "point-to-plane"}) {
    IcpConfig c;
    c.method = method;
    c.voxel_m = 0.0;
    c.max_correspondence_m = 0.2;
    c.max_iterations = 60;
    const IcpResult r = icp_align(source, target, Eigen::Matrix4d::Identity(), c);
    const Eigen::Matrix4d E = T.inverse() * r.T_target_source;
    EXPECT_LT(E.block(0, 3, 3, 1).norm(), 2e-3) << method;
    EXPECT_LT(rotation_angle_deg(E.topLeftCorner<3, 3>()), 0.1) << method;
  }
}

TEST(PointIcp, TooFewPointsIsAnError) {
  Eigen::Matrix3Xf few = Eigen::Matrix3Xf::Random(3, 5);
  EXPECT_THROW(icp_align(few, few, Eigen::Matrix4d::Identity(), IcpConfig{}), Error);
}

// Real spinning-LiDAR pair with a registration-derived reference (~1 cm).
TEST(PointIcp, RecoversTheLidarScanPairReference) {
  HIGS_REQUIRE_DATA(dir, "lidar-scan-pair/data");
  const Eigen::Matrix3Xf source = cloud(read_ply(dir + "/source.ply"));
  const Eigen::Matrix3Xf target = cloud(read_ply(dir + "/target.ply"));
  const Eigen::Matrix4d ref = read_matrix(dir + "/T_target_source.txt");
  IcpConfig c;
  c.voxel_m = 0.1;
  c.max_correspondence_m = 0.5;
  c.max_iterations = 100;
  const IcpResult r = icp_align(source, target, Eigen::Matrix4d::Identity(), c);
  EXPECT_TRUE(r.converged);
  const Eigen::Matrix4d E = ref.inverse() * r.T_target_source;
  EXPECT_LT(E.block(0, 3, 3, 1).norm(), 0.03);
  EXPECT_LT(rotation_angle_deg(E.topLeftCorner<3, 3>()), 0.3);
  std::printf("  lidar pair: %d / %d points, error %.2f cm, %.3f deg\n", r.source_points, r.target_points,
              100 * E.block(0, 3, 3, 1).norm(), rotation_angle_deg(E.topLeftCorner<3, 3>()));
}

}  // namespace
}  // namespace higs
