// Pose fixtures shared by the trajectory tests.
#pragma once
#include <Eigen/Geometry>

#include <random>
#include <vector>

namespace higs::test {

// Rigid pose from an axis-angle vector (rad) and a translation.
inline Eigen::Matrix4d pose(const Eigen::Vector3d& axis_angle, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const double a = axis_angle.norm();
  if (a > 0) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, axis_angle / a).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

// A wiggly seeded path of n poses (about 1 m steps).
inline std::vector<Eigen::Matrix4d> random_path(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Matrix4d> out;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (size_t i = 0; i < n; ++i) {
    out.push_back(T);
    T = T * pose({0.05 * g(rng), 0.05 * g(rng), 0.1 * g(rng)},
                 {1.0 + 0.1 * g(rng), 0.1 * g(rng), 0.1 * g(rng)});
  }
  return out;
}

}  // namespace higs::test
