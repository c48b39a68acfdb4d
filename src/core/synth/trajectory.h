// Smooth, collision-free camera trajectories inside a synthetic indoor scene
// (OpenCV camera: x right, y down, z forward; poses T_world_cam).
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/synth/types.h"

namespace higs::synth {

struct Trajectory {
  std::vector<double> timestamps_s;
  std::vector<Eigen::Matrix4d> T_world_cam;  // camera (or sensor) into world
  size_t size() const { return T_world_cam.size(); }
};

struct TrajectoryConfig {
  std::string type = "room_tour";  // "room_tour" (closed smooth loop) or "look_around"
  int num_poses = 300;
  double rate_hz = 30.0;           // timestamps i / rate_hz
  double min_height_m = 1.2;       // camera height range (room tour oscillates inside it)
  double max_height_m = 1.6;
  double clearance_m = 0.3;        // minimum scene SDF at every camera centre
  double pitch_deg = -15.0;        // mean pitch (negative = looking down)
  double pitch_amplitude_deg = 8.0;
  double look_inward = 0.6;        // room tour: 0 = look along the path, 1 = 90 deg inward
  int loops = 1;                   // room tour: times around the loop
  double look_around_turns = 1.0;  // look-around: full yaw turns

  static TrajectoryConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

// A trajectory of config.num_poses poses. Throws higs::Error when no path
// with the required clearance is found in the scene.
Trajectory generate_trajectory(const IndoorScene& scene, const TrajectoryConfig& config,
                               uint64_t seed);

// OpenCV-convention camera at `eye` looking at `target` with world +z up.
Eigen::Matrix4d look_at_cam(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// Same from a forward direction (need not be unit; must not be parallel to z).
Eigen::Matrix4d camera_from_forward(const Eigen::Vector3d& eye, const Eigen::Vector3d& forward);

// Closed centripetal-free uniform Catmull-Rom spline through `control` (xy),
// resampled at `n` points equally spaced in arc length.
std::vector<Eigen::Vector2d> closed_spline(const std::vector<Eigen::Vector2d>& control, int n);

}  // namespace higs::synth
