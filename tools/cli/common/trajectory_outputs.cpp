#include "cli/common/trajectory_outputs.h"

#include <filesystem>

#include "core/base/error.h"
#include "core/viz/mesh_render.h"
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
  try {
    return parse_pose_string(text);  // the one pose-text parser (core/viz/mesh_render.h)
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
}

}  // namespace higs::cli
