#include "core/data/tum.h"

#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/geometry/trajectory.h"
#include "core/base/file_util.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

struct Stamped {
  double t = 0.0;
  std::string path;
};

struct StampedPose {
  double t = 0.0;
  Eigen::Matrix4d T;
};

// "timestamp path" lines of rgb.txt / depth.txt, sorted by time.
std::vector<Stamped> read_file_list(const std::string& root, const std::string& name) {
  const std::string file = (fs::path(root) / name).string();
  if (!fs::exists(file)) throw Error("tum: missing '" + file + "'");
  std::istringstream in(read_file(file));
  std::vector<Stamped> out;
  std::string line;
  int64_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ls(line);
    Stamped s;
    if (!(ls >> s.t >> s.path)) {
      throw Error("tum: '" + file + "' line " + std::to_string(line_no) +
                  ": expected 'timestamp path'");
    }
    s.path = (fs::path(root) / s.path).string();
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const Stamped& a, const Stamped& b) { return a.t < b.t; });
  return out;
}

std::vector<StampedPose> read_groundtruth(const std::string& file) {
  const Trajectory traj = read_tum_trajectory(file);
  std::vector<StampedPose> out;
  for (size_t i = 0; i < traj.size(); ++i) out.push_back({traj.timestamps_s[i], traj.T_world_sensor[i]});
  std::sort(out.begin(), out.end(),
            [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  return out;
}

// Index of the entry nearest to t (list sorted by time, non-empty).
template <class T>
size_t nearest(const std::vector<T>& v, double t) {
  auto it = std::lower_bound(v.begin(), v.end(), t, [](const T& a, double x) { return a.t < x; });
  if (it == v.end()) return v.size() - 1;
  const size_t j = static_cast<size_t>(it - v.begin());
  if (j > 0 && std::abs(v[j - 1].t - t) <= std::abs(v[j].t - t)) return j - 1;
  return j;
}

// Pose at time t between the bracketing samples (translation linear, rotation slerp).
bool interpolate(const std::vector<StampedPose>& gt, double t, double max_gap,
                 Eigen::Matrix4d& T) {
  auto it = std::lower_bound(gt.begin(), gt.end(), t,
                             [](const StampedPose& a, double x) { return a.t < x; });
  if (it != gt.end() && it->t == t) {
    T = it->T;
    return true;
  }
  if (it == gt.begin() || it == gt.end()) return false;
  const StampedPose& a = *(it - 1);
  const StampedPose& b = *it;
  if (t - a.t > max_gap || b.t - t > max_gap) return false;
  const double s = (t - a.t) / (b.t - a.t);
  const Eigen::Quaterniond qa(Eigen::Matrix3d(a.T.topLeftCorner<3, 3>()));
  const Eigen::Quaterniond qb(Eigen::Matrix3d(b.T.topLeftCorner<3, 3>()));
  T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = qa.slerp(s, qb).toRotationMatrix();
  T.topRightCorner<3, 1>() =
      (1 - s) * a.T.topRightCorner<3, 1>() + s * b.T.topRightCorner<3, 1>();
  return true;
}

PinholeCamera make_camera(double fx, double fy, double cx, double cy) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  return c;
}

}  // namespace

PinholeCamera TumDataset::default_camera(const std::string& path) {
  // Calibrated values published on the TUM RGB-D "file formats" page.
  const std::string name = fs::path(path).lexically_normal().string();
  if (name.find("freiburg2") != std::string::npos || name.find("fr2") != std::string::npos)
    return make_camera(520.9, 521.0, 325.1, 249.7);
  if (name.find("freiburg3") != std::string::npos || name.find("fr3") != std::string::npos)
    return make_camera(535.4, 539.2, 320.1, 247.6);
  return make_camera(517.3, 516.5, 318.6, 255.3);
}

TumDataset::TumDataset(const std::string& path, TumOptions options) : RgbdFileDataset("tum") {
  if (!fs::is_directory(path)) throw Error("tum: folder '" + path + "' does not exist");
  depth_scale_ = options.depth_scale;
  std::string k_file = options.intrinsics_file;
  if (k_file.empty() && fs::exists(fs::path(path) / "intrinsics.json"))
    k_file = (fs::path(path) / "intrinsics.json").string();
  camera_ = k_file.empty() ? default_camera(path) : read_intrinsics_json(k_file);

  const auto depth = read_file_list(path, "depth.txt");
  const auto rgb = read_file_list(path, "rgb.txt");
  const std::string gt_file = (fs::path(path) / "groundtruth.txt").string();
  const bool has_gt = fs::exists(gt_file);
  const auto gt = has_gt ? read_groundtruth(gt_file) : std::vector<StampedPose>{};

  for (const auto& d : depth) {
    const int64_t i = static_cast<int64_t>(entries_.size());
    RgbdFileEntry e;
    e.depth_path = d.path;
    e.timestamp_s = d.t;
    if (!rgb.empty()) {
      const auto& c = rgb[nearest(rgb, d.t)];
      if (std::abs(c.t - d.t) <= options.max_dt_s) e.rgb_path = c.path;
    }
    if (has_gt) {
      Eigen::Matrix4d T;
      if (!interpolate(gt, d.t, options.max_pose_gap_s, T)) {
        ++dropped_;
        continue;
      }
      e.T_world_cam = validated_pose(T, gt_file, i);
    }
    entries_.push_back(std::move(e));
  }
  if (dropped_ > 0) {
    spdlog::info("tum: {} of {} depth frames have no ground-truth pose and were dropped",
                 dropped_, depth.size());
  }
  finish_index(path, has_gt);
}

}  // namespace higs
