// The point-cloud baseline of submap alignment (the ICP row of the paper's
// Table 4, after Choi et al. 2015): each submap's cloud (points on its own
// zero level set, submap_overlap.h) is registered with PCL
// (slam/tracking/point_icp.h; its correspondence cut-off is the robust
// kernel) to the union of the clouds of the submaps before it, in order,
// at their current poses. Submap 0 stays fixed, as in the feature
// alignment. Free of torch.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "slam/tracking/point_icp.h"

namespace higs {

struct SubmapIcpResult {
  std::vector<Eigen::Matrix4d> aligned;
  std::vector<bool> converged;  // per submap (submap 0: true)
  std::vector<double> fitness;  // PCL's mean squared pair distance (m^2)
  double time_s = 0;
};

// clouds: one 3xN cloud per submap in its own frame; T_world_submap: the
// initial poses. A submap whose cloud or whose predecessors' union is too
// small to register keeps its pose (converged false).
SubmapIcpResult align_submaps_icp(const std::vector<Eigen::Matrix3Xf>& clouds,
                                  const std::vector<Eigen::Matrix4d>& T_world_submap, const IcpConfig& config);

}  // namespace higs
