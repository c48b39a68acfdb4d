// Drifting odometry (model in synth_odometry.h).
#include "core/synth/odometry.h"

#include <Eigen/Geometry>
#include <cmath>

namespace higs::synth {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

Eigen::Matrix4d rigid_inverse(const Eigen::Matrix4d& T) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = T.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -inv.topLeftCorner<3, 3>() * T.topRightCorner<3, 1>();
  return inv;
}

}  // namespace

OdometryConfig OdometryConfig::from_json(const Json& j, const std::string& path) {
  OdometryConfig c;
  ConfigReader r(j, path);
  r.get("seed", c.seed);
  r.get("rot_rw_deg_per_sqrt_m", c.rot_rw_deg_per_sqrt_m);
  r.get("rot_white_deg", c.rot_white_deg);
  r.get("rot_bias_deg_per_m", c.rot_bias_deg_per_m);
  r.get("trans_rw_m_per_sqrt_m", c.trans_rw_m_per_sqrt_m);
  r.get("trans_white_m", c.trans_white_m);
  r.get("trans_scale_error", c.trans_scale_error);
  r.finish();
  c.validate(path);
  return c;
}

Json OdometryConfig::to_json() const {
  return Json{{"seed", seed},
              {"rot_rw_deg_per_sqrt_m", rot_rw_deg_per_sqrt_m},
              {"rot_white_deg", rot_white_deg},
              {"rot_bias_deg_per_m", rot_bias_deg_per_m},
              {"trans_rw_m_per_sqrt_m", trans_rw_m_per_sqrt_m},
              {"trans_white_m", trans_white_m},
              {"trans_scale_error", trans_scale_error}};
}

void OdometryConfig::validate(const std::string& path) const {
  const auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  config_require(rot_rw_deg_per_sqrt_m >= 0, key("rot_rw_deg_per_sqrt_m"), "must be >= 0",
                 rot_rw_deg_per_sqrt_m);
  config_require(rot_white_deg >= 0, key("rot_white_deg"), "must be >= 0", rot_white_deg);
  config_require(std::isfinite(rot_bias_deg_per_m), key("rot_bias_deg_per_m"), "must be finite",
                 rot_bias_deg_per_m);
  config_require(trans_rw_m_per_sqrt_m >= 0, key("trans_rw_m_per_sqrt_m"), "must be >= 0",
                 trans_rw_m_per_sqrt_m);
  config_require(trans_white_m >= 0, key("trans_white_m"), "must be >= 0", trans_white_m);
  config_require(trans_scale_error > -1.0 && std::isfinite(trans_scale_error),
                 key("trans_scale_error"), "must be finite and > -1", trans_scale_error);
}

// Closed-form SE(3) exponential (e.g. Barfoot, "State Estimation for
// Robotics", Sec. 7.1.3): R = Exp(omega), t = V nu with
// V = I + (1 - cos th)/th^2 W + (th - sin th)/th^3 W^2, Taylor terms near 0.
Eigen::Matrix4d se3_exp(const Eigen::Matrix<double, 6, 1>& xi) {
  const Eigen::Vector3d w = xi.head<3>(), v = xi.tail<3>();
  const double th = w.norm();
  const Eigen::Matrix3d W = hat(w), W2 = W * W;
  Eigen::Matrix3d R, V;
  if (th < 1e-6) {
    R = Eigen::Matrix3d::Identity() + W + 0.5 * W2;
    V = Eigen::Matrix3d::Identity() + 0.5 * W + W2 / 6.0;
  } else {
    R = Eigen::AngleAxisd(th, w / th).toRotationMatrix();
    V = Eigen::Matrix3d::Identity() + (1.0 - std::cos(th)) / (th * th) * W +
        (th - std::sin(th)) / (th * th * th) * W2;
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = V * v;
  return T;
}

OdometrySimulator::OdometrySimulator(const OdometryConfig& config)
    : config_(config), rng_(splitmix64(config.seed)) {
  config_.validate("odometry");
}

Eigen::Matrix4d OdometrySimulator::next(const Eigen::Matrix4d& T_world_sensor_gt) {
  if (!started_) {  // the first estimate is anchored at the ground truth
    started_ = true;
    T_prev_gt_ = T_world_sensor_gt;
    return T_world_sensor_gt;
  }
  const Eigen::Matrix4d dT = rigid_inverse(T_prev_gt_) * T_world_sensor_gt;
  T_prev_gt_ = T_world_sensor_gt;
  const double d = dT.topRightCorner<3, 1>().norm();

  // Six normals every frame, so a stream's noise does not depend on the rates.
  Eigen::Matrix<double, 6, 1> n;
  for (int k = 0; k < 6; ++k) n[k] = rng_.normal();
  const double rot_rw = config_.rot_rw_deg_per_sqrt_m * kDegToRad;
  const double rot_white = config_.rot_white_deg * kDegToRad;
  const double sigma_r = std::sqrt(rot_rw * rot_rw * d + rot_white * rot_white);
  const double sigma_t = std::sqrt(config_.trans_rw_m_per_sqrt_m * config_.trans_rw_m_per_sqrt_m * d +
                                   config_.trans_white_m * config_.trans_white_m);
  const Eigen::Vector3d up_body = T_world_sensor_gt.topLeftCorner<3, 3>().transpose().col(2);
  Eigen::Matrix<double, 6, 1> xi;
  xi.head<3>() = sigma_r * n.head<3>() + config_.rot_bias_deg_per_m * kDegToRad * d * up_body;
  xi.tail<3>() = sigma_t * n.tail<3>();

  const bool noise_free = xi.isZero(0.0) && config_.trans_scale_error == 0.0;
  if (exact_ && noise_free) return T_world_sensor_gt;  // E stays exactly the identity
  exact_ = false;

  Eigen::Matrix4d dT_measured = dT;
  dT_measured.topRightCorner<3, 1>() *= 1.0 + config_.trans_scale_error;
  // odom_i = odom_{i-1} S(dT) Exp(xi) and odom = T_gt E  =>  E_i = dT^-1 E_{i-1} S(dT) Exp(xi).
  Eigen::Matrix4d E = rigid_inverse(dT) * T_gt_odom_ * dT_measured * se3_exp(xi);
  // Re-orthonormalise: thousands of products must stay a rotation.
  E.topLeftCorner<3, 3>() =
      Eigen::Quaterniond(Eigen::Matrix3d(E.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
  T_gt_odom_ = E;
  return T_world_sensor_gt * T_gt_odom_;
}

std::vector<Eigen::Matrix4d> simulate_odometry(const std::vector<Eigen::Matrix4d>& T_world_sensor_gt,
                                               const OdometryConfig& config) {
  OdometrySimulator sim(config);
  std::vector<Eigen::Matrix4d> out;
  out.reserve(T_world_sensor_gt.size());
  for (const auto& T : T_world_sensor_gt) out.push_back(sim.next(T));
  return out;
}

}  // namespace higs::synth
