// Drifting odometry beside ground-truth poses, for the synthetic world
// (docs/ARCHITECTURE.md) and for pose-noise experiments (the paper's encoders are
// trained with simulated pose noise, App. B.2).
//
// Model: odometry integrates noisy relative motions,
//   odom_0 = T_0,   odom_i = odom_{i-1} * S(dT_i) * Exp(xi_i),   dT_i = T_{i-1}^-1 T_i,
// where S scales the translation of dT_i by (1 + trans_scale_error) and
// xi_i = (omega, nu) in se(3) (rotation first, body frame of step i) is
//   omega ~ N(0, (rot_rw^2 * d + rot_white^2) I) + rot_bias * d * up_body,
//   nu    ~ N(0, (trans_rw^2 * d + trans_white^2) I),
// with d = |translation of dT_i| in metres and up_body the world z axis in the
// sensor frame. Random-walk terms (per sqrt(m)) make the error variance grow
// linearly with distance whatever the frame rate; white terms act once per
// frame; the bias (a heading drift about gravity, the dominant error of wheel
// and visual odometry) and the scale error grow linearly with distance.
// All rates zero give the ground truth exactly.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "core/base/config.h"
#include "core/base/stable_random.h"

namespace higs::synth {

struct OdometryConfig {
  uint64_t seed = 3;
  double rot_rw_deg_per_sqrt_m = 0.3;    // rotation random walk
  double rot_white_deg = 0.02;           // rotation white noise per frame
  double rot_bias_deg_per_m = 0.2;       // heading drift about the world z axis
  double trans_rw_m_per_sqrt_m = 0.005;  // translation random walk
  double trans_white_m = 0.0005;         // translation white noise per frame
  double trans_scale_error = 0.005;      // m of extra travel per m travelled

  static OdometryConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

// SE(3) exponential of xi = (omega, nu), rotation first; 4x4 homogeneous.
Eigen::Matrix4d se3_exp(const Eigen::Matrix<double, 6, 1>& xi);

// Streaming simulator: feed ground-truth poses in order, get odometry poses.
class OdometrySimulator {
 public:
  explicit OdometrySimulator(const OdometryConfig& config);

  // T_world_sensor of the next frame (ground truth) -> drifting estimate.
  Eigen::Matrix4d next(const Eigen::Matrix4d& T_world_sensor_gt);

  // Error of the latest estimate: T_gt^-1 * odom (identity = no drift).
  const Eigen::Matrix4d& error() const { return T_gt_odom_; }

 private:
  OdometryConfig config_;
  StableRng rng_;
  bool started_ = false;
  bool exact_ = true;  // T_gt_odom_ is exactly the identity so far
  Eigen::Matrix4d T_prev_gt_ = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d T_gt_odom_ = Eigen::Matrix4d::Identity();
};

// Batch form: one odometry pose per ground-truth pose.
std::vector<Eigen::Matrix4d> simulate_odometry(const std::vector<Eigen::Matrix4d>& T_world_sensor_gt,
                                               const OdometryConfig& config);

}  // namespace higs::synth
