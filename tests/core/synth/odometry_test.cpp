#include "core/synth/odometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/base/error.h"

namespace higs::synth {
namespace {

// A camera driving round a 2 m radius circle at 1 m height, 2 cm per frame,
// looking along its direction of travel (z forward, y down).
std::vector<Eigen::Matrix4d> circle_trajectory(int frames) {
  std::vector<Eigen::Matrix4d> out;
  const double radius = 2.0, step_m = 0.02;
  for (int i = 0; i < frames; ++i) {
    const double a = i * step_m / radius;
    const Eigen::Vector3d pos(radius * std::cos(a), radius * std::sin(a), 1.0);
    const Eigen::Vector3d fwd(-std::sin(a), std::cos(a), 0.0);
    const Eigen::Vector3d down(0, 0, -1);
    Eigen::Matrix3d R;
    R.col(2) = fwd;
    R.col(1) = down;
    R.col(0) = down.cross(fwd);
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R;
    T.topRightCorner<3, 1>() = pos;
    out.push_back(T);
  }
  return out;
}

double translation_error(const Eigen::Matrix4d& gt, const Eigen::Matrix4d& est) {
  return (gt.topRightCorner<3, 1>() - est.topRightCorner<3, 1>()).norm();
}

double rotation_error_deg(const Eigen::Matrix4d& gt, const Eigen::Matrix4d& est) {
  const Eigen::Matrix3d dR = gt.topLeftCorner<3, 3>().transpose() * est.topLeftCorner<3, 3>();
  return Eigen::AngleAxisd(dR).angle() * 180.0 / M_PI;
}

TEST(SynthOdometry, ZeroRatesGiveGroundTruthExactly) {
  OdometryConfig c;
  c.rot_rw_deg_per_sqrt_m = c.rot_white_deg = c.rot_bias_deg_per_m = 0.0;
  c.trans_rw_m_per_sqrt_m = c.trans_white_m = c.trans_scale_error = 0.0;
  const auto gt = circle_trajectory(500);
  const auto odom = simulate_odometry(gt, c);
  ASSERT_EQ(odom.size(), gt.size());
  for (size_t i = 0; i < gt.size(); ++i) EXPECT_TRUE(odom[i] == gt[i]) << i;
}

TEST(SynthOdometry, DriftGrowsWithDistance) {
  const auto gt = circle_trajectory(1001);  // 20 m
  double err_5m = 0, err_20m = 0, rot_5m = 0, rot_20m = 0;
  const int runs = 20;
  for (int s = 0; s < runs; ++s) {
    OdometryConfig c;
    c.seed = 100 + s;
    const auto odom = simulate_odometry(gt, c);
    EXPECT_TRUE(odom[0] == gt[0]);
    err_5m += translation_error(gt[250], odom[250]) / runs;
    err_20m += translation_error(gt[1000], odom[1000]) / runs;
    rot_5m += rotation_error_deg(gt[250], odom[250]) / runs;
    rot_20m += rotation_error_deg(gt[1000], odom[1000]) / runs;
    // Estimates stay rigid transforms.
    const Eigen::Matrix3d R = odom[1000].topLeftCorner<3, 3>();
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  }
  RecordProperty("mean_trans_err_5m", std::to_string(err_5m));
  RecordProperty("mean_trans_err_20m", std::to_string(err_20m));
  RecordProperty("mean_rot_err_5m_deg", std::to_string(rot_5m));
  RecordProperty("mean_rot_err_20m_deg", std::to_string(rot_20m));
  EXPECT_GT(err_5m, 0.0);
  EXPECT_GT(err_20m, 2.0 * err_5m);
  EXPECT_GT(rot_20m, 1.5 * rot_5m);
  // Heading bias 0.2 deg/m over 20 m gives ~4 deg; random walk adds ~1.3 deg rms.
  EXPECT_GT(rot_20m, 2.0);
  EXPECT_LT(rot_20m, 8.0);
}

TEST(SynthOdometry, ScaleErrorAloneStretchesAStraightLine) {
  OdometryConfig c;
  c.rot_rw_deg_per_sqrt_m = c.rot_white_deg = c.rot_bias_deg_per_m = 0.0;
  c.trans_rw_m_per_sqrt_m = c.trans_white_m = 0.0;
  c.trans_scale_error = 0.01;
  std::vector<Eigen::Matrix4d> gt(101, Eigen::Matrix4d::Identity());
  for (int i = 0; i < 101; ++i) gt[i](0, 3) = 0.1 * i;
  const auto odom = simulate_odometry(gt, c);
  EXPECT_NEAR(odom[100](0, 3), 10.0 * 1.01, 1e-9);
  EXPECT_NEAR(odom[100](1, 3), 0.0, 1e-12);
}

TEST(SynthOdometry, DeterministicPerSeed) {
  const auto gt = circle_trajectory(200);
  OdometryConfig c;
  const auto a = simulate_odometry(gt, c);
  const auto b = simulate_odometry(gt, c);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i] == b[i]);
  c.seed = 4;
  const auto d = simulate_odometry(gt, c);
  EXPECT_FALSE(a.back() == d.back());
  // The streaming form equals the batch form.
  OdometrySimulator sim(OdometryConfig{});
  for (size_t i = 0; i < gt.size(); ++i) EXPECT_TRUE(sim.next(gt[i]) == a[i]);
  EXPECT_LT((gt.back() * sim.error() - a.back()).norm(), 1e-12);
}

TEST(SynthOdometry, Se3ExpMatchesSmallAngleAndInverse) {
  Eigen::Matrix<double, 6, 1> xi;
  xi << 0.3, -0.2, 0.5, 1.0, 2.0, -0.5;
  const Eigen::Matrix4d T = se3_exp(xi);
  const Eigen::Matrix4d Tinv = se3_exp(-xi);
  EXPECT_LT((T * Tinv - Eigen::Matrix4d::Identity()).norm(), 1e-12);
  // Both sides of the small-angle branch agree with the series
  // R = I + W + W^2/2, V = I + W/2 + W^2/6 (error O(theta^3)).
  for (double s : {0.999, 1.001}) {
    const Eigen::Matrix<double, 6, 1> t = xi * (s * 1e-6 / xi.head<3>().norm());
    Eigen::Matrix3d W;
    W << 0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0;
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
    Eigen::Matrix4d ref = Eigen::Matrix4d::Identity();
    ref.topLeftCorner<3, 3>() = I + W + 0.5 * W * W;
    ref.topRightCorner<3, 1>() = (I + 0.5 * W + W * W / 6.0) * t.tail<3>();
    EXPECT_LT((se3_exp(t) - ref).norm(), 1e-14) << s;
  }
  EXPECT_TRUE(se3_exp(Eigen::Matrix<double, 6, 1>::Zero()) == Eigen::Matrix4d::Identity());
}

TEST(SynthOdometry, ConfigRoundTripAndValidation) {
  OdometryConfig c;
  c.rot_bias_deg_per_m = -0.1;
  EXPECT_EQ(OdometryConfig::from_json(c.to_json(), "odometry").to_json(), c.to_json());
  EXPECT_THROW(OdometryConfig::from_json(Json{{"trans_white_m", -1.0}}, "odometry"), Error);
  EXPECT_THROW(OdometryConfig::from_json(Json{{"drift", 1.0}}, "odometry"), Error);
}

}  // namespace
}  // namespace higs::synth
