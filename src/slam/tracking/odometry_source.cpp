#include "slam/tracking/odometry_source.h"

#include <cmath>

#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"

namespace higs {
namespace {

class PoseListOdometry : public OdometrySource {
 public:
  PoseListOdometry(std::string name, std::vector<Eigen::Matrix4d> poses, bool own_start)
      : name_(std::move(name)), poses_(std::move(poses)), own_start_(own_start) {}
  std::string name() const override { return name_; }
  Eigen::Matrix4d motion(const Frame&, int64_t index) override {
    if (index < 0 || index >= int64_t(poses_.size())) {
      throw Error("odometry '" + name_ + "': no pose for frame " + std::to_string(index));
    }
    const Eigen::Matrix4d& cur = poses_[size_t(index)];
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (prev_ >= 0) m = poses_[size_t(prev_)].inverse() * cur;
    prev_ = index;
    return m;
  }
  Eigen::Matrix4d start_pose(const Frame& first) const override {
    return own_start_ ? poses_.at(size_t(first.index)) : first.T_world_sensor;
  }

 private:
  std::string name_;
  std::vector<Eigen::Matrix4d> poses_;
  bool own_start_;
  int64_t prev_ = -1;
};

class ConstantVelocityOdometry : public OdometrySource {
 public:
  std::string name() const override { return "constant-velocity"; }
  Eigen::Matrix4d motion(const Frame&, int64_t) override { return velocity_; }
  void observe_estimate(const Eigen::Matrix4d& T) override {
    if (have_last_) velocity_ = last_.inverse() * T;
    last_ = T;
    have_last_ = true;
  }

 private:
  Eigen::Matrix4d velocity_ = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d last_ = Eigen::Matrix4d::Identity();
  bool have_last_ = false;
};

// Sensor-frame points of a frame for ICP: every stride-th pixel (RGB-D) or
// point (LiDAR) within (min, max] metres.
Eigen::Matrix3Xf icp_points(const Frame& f, int stride, double max_depth_m) {
  torch::Tensor p;
  if (f.depth.defined()) {
    // Every stride-th pixel per axis kept, the rest marked invalid.
    auto keep = torch::zeros_like(f.depth, torch::kBool);
    keep.slice(0, 0, keep.size(0), stride).slice(1, 0, keep.size(1), stride).fill_(true);
    keep = keep.logical_and(f.depth <= float(max_depth_m));
    p = f.camera.unproject(torch::where(keep, f.depth, torch::zeros_like(f.depth)));
  } else if (f.points.defined()) {
    p = f.points.to(torch::kFloat32).slice(0, 0, f.points.size(0), stride);
    const auto r = p.norm(2, 1);
    p = p.index_select(0, ((r > 0.05).logical_and(r <= float(max_depth_m))).nonzero().squeeze(1));
  } else {
    throw Error("frame " + std::to_string(f.index) + " has neither depth nor points for ICP");
  }
  p = p.to(torch::kFloat32).contiguous();
  Eigen::Matrix3Xf out(3, p.size(0));
  const float* d = p.data_ptr<float>();
  for (int64_t i = 0; i < p.size(0); ++i) out.col(i) << d[3 * i], d[3 * i + 1], d[3 * i + 2];
  return out;
}

class IcpOdometry : public OdometrySource {
 public:
  explicit IcpOdometry(const OdometrySourceConfig& c) : c_(c) {}
  std::string name() const override { return "icp"; }
  Eigen::Matrix4d motion(const Frame& f, int64_t) override {
    IcpCloud cur = prepare_icp_cloud(icp_points(f, c_.icp_pixel_stride, c_.icp_max_depth_m), c_.icp);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (have_prev_) {
      // target = previous frame, source = current: T_prev_cur, started from
      // the last motion (constant velocity).
      try {
        const IcpResult r = icp_align(cur, prev_, velocity_, c_.icp);
        m = r.converged && is_rigid(r.T_target_source, 1e-4) ? r.T_target_source : velocity_;
      } catch (const Error&) {
        m = velocity_;  // too little depth: keep moving as before
      }
      velocity_ = m;
    }
    prev_ = std::move(cur);
    have_prev_ = true;
    return m;
  }

 private:
  OdometrySourceConfig c_;
  IcpCloud prev_;
  bool have_prev_ = false;
  Eigen::Matrix4d velocity_ = Eigen::Matrix4d::Identity();
};

}  // namespace

IcpConfig OdometrySourceConfig::default_icp() {
  IcpConfig c;
  c.voxel_m = 0.08;
  c.max_iterations = 10;
  return c;
}

OdometrySourceConfig OdometrySourceConfig::from_json(const Json& j, const std::string& path) {
  OdometrySourceConfig c;
  ConfigReader r(j, path);
  r.section("icp", c.icp);
  r.get("icp_pixel_stride", c.icp_pixel_stride);
  r.get("icp_max_depth_m", c.icp_max_depth_m);
  r.finish();
  c.validate(path);
  return c;
}

Json OdometrySourceConfig::to_json() const {
  return {{"icp", icp.to_json()}, {"icp_pixel_stride", icp_pixel_stride}, {"icp_max_depth_m", icp_max_depth_m}};
}

void OdometrySourceConfig::validate(const std::string& path) const {
  icp.validate(config_key_path(path, "icp"));
  config_require(icp_pixel_stride > 0, config_key_path(path, "icp_pixel_stride"), "must be > 0",
                 icp_pixel_stride);
  config_require(std::isfinite(icp_max_depth_m) && icp_max_depth_m > 0,
                 config_key_path(path, "icp_max_depth_m"), "must be > 0", icp_max_depth_m);
}

std::string odometry_source_names() { return "gt, dataset, icp, constant-velocity"; }

std::unique_ptr<OdometrySource> make_odometry_source(const std::string& kind, const Dataset& ds,
                                                     const OdometrySourceConfig& c) {
  c.validate("odometry");
  if (kind == "gt") {
    const GroundTruth* gt = ds.ground_truth();
    if (!gt || int64_t(gt->T_world_sensor.size()) != ds.size()) {
      throw Error("--odometry gt: dataset '" + ds.name() + "' has no ground-truth poses (use icp or constant-velocity)");
    }
    return std::make_unique<PoseListOdometry>("gt", gt->T_world_sensor, false);
  }
  if (kind == "dataset") {
    const auto* odom = ds.odometry();
    if (!odom || int64_t(odom->size()) != ds.size()) {
      throw Error("--odometry dataset: dataset '" + ds.name() +
                  "' has no odometry of its own (odometry.txt; use icp or constant-velocity)");
    }
    return std::make_unique<PoseListOdometry>("dataset", *odom, true);
  }
  if (kind == "icp") return std::make_unique<IcpOdometry>(c);
  if (kind == "constant-velocity") return std::make_unique<ConstantVelocityOdometry>();
  throw Error("unknown odometry source '" + kind + "' (expected one of: " + odometry_source_names() + ")");
}

}  // namespace higs
