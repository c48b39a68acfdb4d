#include "slam/alignment/submap_icp.h"

#include "core/base/clock.h"
#include "core/base/error.h"

namespace higs {

SubmapIcpResult align_submaps_icp(const std::vector<Eigen::Matrix3Xf>& clouds,
                                  const std::vector<Eigen::Matrix4d>& T_world_submap, const IcpConfig& config) {
  if (clouds.size() != T_world_submap.size()) {
    throw Error("align_submaps_icp: " + std::to_string(clouds.size()) + " clouds for " +
                std::to_string(T_world_submap.size()) + " poses");
  }
  const auto t0 = Clock::now();
  SubmapIcpResult r;
  r.aligned = T_world_submap;
  r.converged.assign(clouds.size(), false);
  r.fitness.assign(clouds.size(), 0.0);
  if (!clouds.empty()) r.converged[0] = true;
  for (size_t u = 1; u < clouds.size(); ++u) {
    Eigen::Index n = 0;
    for (size_t v = 0; v < u; ++v) n += clouds[v].cols();
    Eigen::Matrix3Xf target(3, n);
    Eigen::Index at = 0;
    for (size_t v = 0; v < u; ++v) {
      const Eigen::Matrix3f R = r.aligned[v].topLeftCorner<3, 3>().cast<float>();
      const Eigen::Vector3f t = r.aligned[v].topRightCorner<3, 1>().cast<float>();
      target.middleCols(at, clouds[v].cols()) = (R * clouds[v]).colwise() + t;
      at += clouds[v].cols();
    }
    try {
      const IcpResult icp = icp_align(clouds[u], target, r.aligned[u], config);
      r.converged[u] = icp.converged;
      r.fitness[u] = icp.fitness;
      if (icp.converged) r.aligned[u] = icp.T_target_source;
    } catch (const Error&) {
      // Too few points to register: the pose stays as it was.
    }
  }
  r.time_s = seconds_since(t0);
  return r;
}

}  // namespace higs
