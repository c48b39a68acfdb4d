#include "cli/common/trajectory_outputs.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/base/error.h"
#include "core/viz/trajectory_plot.h"

namespace higs::cli {
namespace {

std::vector<Eigen::Vector3d> traj_positions(const Trajectory& t) {
  std::vector<Eigen::Vector3d> p;
  for (const auto& T : t.T_world_sensor) p.push_back(T.topRightCorner<3, 1>());
  return p;
}

}  // namespace

void write_trajectory_outputs(const std::string& dir, const Trajectory& estimate, const Trajectory& odometry,
                              const Trajectory& reference, const SdfMap* map, const std::string& title) {
  const std::filesystem::path out(dir);
  write_tum_trajectory((out / "trajectory.txt").string(), estimate);
  write_kitti_trajectory((out / "trajectory_kitti.txt").string(), estimate);
  if (!odometry.empty()) write_tum_trajectory((out / "odometry.txt").string(), odometry);
  std::vector<TrajectoryPlotSeries> series;
  if (!reference.empty()) series.push_back({"reference", traj_positions(reference), {60, 60, 60}});
  if (!odometry.empty()) series.push_back({"odometry", traj_positions(odometry), {40, 140, 230}});
  series.push_back({"estimate", traj_positions(estimate), {200, 70, 30}});
  std::vector<TrajectoryPlotOutline> outlines;
  if (map) {
    for (const auto& s : map->submaps) {
      const GridSpec& spec = s.field->grid()->spec();
      const Eigen::Matrix4d& T = s.field->T_world_submap();
      TrajectoryPlotOutline o;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 4) ? spec.bounds_max.x() : spec.bounds_min.x(),
                                     (c & 2) ? spec.bounds_max.y() : spec.bounds_min.y(),
                                     (c & 1) ? spec.bounds_max.z() : spec.bounds_min.z());
        o.points.push_back(T.topLeftCorner<3, 3>() * corner + T.topRightCorner<3, 1>());
      }
      outlines.push_back(std::move(o));
    }
  }
  TrajectoryPlotConfig pc;
  pc.title = title;
  write_trajectory_plot_png((out / "trajectory.png").string(), series, outlines, pc);
}

Eigen::Matrix4d parse_pose_text(const std::string& text, const std::string& what) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      throw Error(what + ": '" + tok + "' is not a number (expected \"tx ty tz qx qy qz qw\")");
    }
  }
  if (v.size() != 7) {
    throw Error(what + ": expected 7 numbers \"tx ty tz qx qy qz qw\", got " + std::to_string(v.size()));
  }
  for (double x : v) {
    if (!std::isfinite(x)) throw Error(what + ": non-finite number in \"" + text + "\"");
  }
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-2) {
    throw Error(what + ": the quaternion has norm " + std::to_string(q.norm()) + ", expected 1");
  }
  q.normalize();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = q.toRotationMatrix();
  T.topRightCorner<3, 1>() << v[0], v[1], v[2];
  return T;
}

}  // namespace higs::cli
