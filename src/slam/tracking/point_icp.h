// Point-cloud registration with PCL's registration module: generalized ICP
// (Segal et al., RSS 2009; plane-to-plane, robust to the sparse, noisy
// clouds of downsampled depth) or point-to-plane ICP (Chen & Medioni 1992).
// Used by the ICP odometry source and as the point-cloud baseline of
// alignment. Free of torch so the PCL headers stay out of torch units.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>

#include "core/base/config.h"

namespace higs {

struct IcpConfig {
  std::string method = "gicp";         // "gicp" or "point-to-plane"
  double voxel_m = 0.04;               // voxel-grid downsampling of both clouds (0 = none)
  double max_correspondence_m = 0.15;  // pairs farther apart are rejected (the robust kernel)
  int max_iterations = 30;
  double transformation_epsilon = 1e-6;
  int normal_neighbours = 15;          // point-to-plane normals / GICP covariances

  static IcpConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct IcpResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  bool converged = false;
  double fitness = 0;     // PCL's mean squared distance of the final pairs (m^2)
  int source_points = 0;  // after downsampling
  int target_points = 0;
};

// A cloud prepared for registration once: downsampled, with its normals
// (point-to-plane) and search tree, so that frame-to-frame odometry
// prepares each frame once instead of twice. Opaque: PCL stays in the .cpp.
class IcpCloud {
 public:
  IcpCloud();
  ~IcpCloud();
  IcpCloud(IcpCloud&&) noexcept;
  IcpCloud& operator=(IcpCloud&&) noexcept;
  int size() const;
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  friend IcpCloud prepare_icp_cloud(const Eigen::Matrix3Xf&, const IcpConfig&);
  std::unique_ptr<Impl> impl_;
};

// points: 3xN (metres; non-finite columns are dropped).
IcpCloud prepare_icp_cloud(const Eigen::Matrix3Xf& points, const IcpConfig& config);

// Returns T with target ~ T * source, starting from `guess`. Throws
// higs::Error when a cloud has fewer than 10 points after downsampling.
IcpResult icp_align(const IcpCloud& source, const IcpCloud& target, const Eigen::Matrix4d& guess,
                    const IcpConfig& config);
// Same on raw 3xN point sets (prepared here).
IcpResult icp_align(const Eigen::Matrix3Xf& source, const Eigen::Matrix3Xf& target,
                    const Eigen::Matrix4d& guess, const IcpConfig& config);

}  // namespace higs
