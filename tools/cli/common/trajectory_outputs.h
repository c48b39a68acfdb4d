// The trajectory files of `slam` and `localize`: trajectory.txt (TUM,
// T_world_sensor per frame), trajectory_kitti.txt (12 numbers per line) and
// trajectory.png (top view: reference, odometry, estimate and the submap
// boxes, with a 1 m scale bar); odometry.txt when an odometry is given.
#pragma once
#include <string>

#include "core/geometry/trajectory.h"
#include "models/fields/sdf_map_io.h"

namespace higs::cli {

// reference / odometry may be empty; map may be null (no submap outlines).
void write_trajectory_outputs(const std::string& dir, const Trajectory& estimate, const Trajectory& odometry,
                              const Trajectory& reference, const SdfMap* map, const std::string& title);

// "tx ty tz qx qy qz qw" (TUM order, Hamilton quaternion, normalised) -> T,
// as parse_pose_string reads it; errors are prefixed with `what`.
Eigen::Matrix4d parse_pose_text(const std::string& text, const std::string& what);

}  // namespace higs::cli
