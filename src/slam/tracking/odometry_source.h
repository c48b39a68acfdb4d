// Where local SLAM gets its pose guesses T_hat (Sec. 3.4.1 of the paper: the
// tracking problem starts from an initial estimate and the trust region
// keeps the solution near it). A source gives the motion T_prev_cur from the
// previous frame to the current one; SLAM applies it to its previous
// estimate, T_hat_k = T_{k-1} * T_prev_cur, and the odometry-only trajectory
// chains the motions from the start pose.
//   gt                 the dataset's poses (plain mapping when tracking is off)
//   dataset            the dataset's own drifting odometry (Dataset::odometry():
//                      the synthetic world's simulator, a folder's odometry.txt)
//   icp                frame-to-frame registration of the downsampled depth
//                      points (point_icp.h, PCL), started from constant velocity
//   constant-velocity  the last estimated motion repeated (no sensor input)
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>

#include "core/base/config.h"
#include "core/data/dataset.h"
#include "slam/tracking/point_icp.h"

namespace higs {

struct OdometrySourceConfig {
  IcpConfig icp = default_icp();
  int icp_pixel_stride = 4;      // every n-th pixel per axis enters ICP
  double icp_max_depth_m = 6.0;  // farther (noisier) depth is left out of ICP

  // GICP at 8 cm voxels, 10 iterations: on 40 frames of synth:0 (320x240)
  // 2.2 cm ATE at 117 ms per frame, against 4.0 cm at 1018 ms with every
  // 2nd pixel, 4 cm voxels and 30 iterations (the denser noisy cloud is no
  // more accurate).
  static IcpConfig default_icp();
  static OdometrySourceConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class OdometrySource {
 public:
  virtual ~OdometrySource() = default;
  virtual std::string name() const = 0;
  // Motion T_prev_cur from the previously given frame to `frame` (dataset
  // frame index `index`); identity for the first frame.
  virtual Eigen::Matrix4d motion(const Frame& frame, int64_t index) = 0;
  // The final estimate of the frame just given (constant velocity uses it).
  virtual void observe_estimate(const Eigen::Matrix4d& T_world_sensor) {}
  // Poses of the source itself, used as the start pose (frame 0): the
  // dataset's pose of frame 0 for every source except "dataset", whose own
  // first pose is used.
  virtual Eigen::Matrix4d start_pose(const Frame& first) const { return first.T_world_sensor; }
};

// "gt", "dataset", "icp", "constant-velocity"; throws higs::Error with one
// clear line when the dataset cannot serve the source (no poses, no odometry).
std::unique_ptr<OdometrySource> make_odometry_source(const std::string& kind, const Dataset& dataset,
                                                     const OdometrySourceConfig& config);

// The names make_odometry_source accepts, for help texts.
std::string odometry_source_names();

}  // namespace higs
