// A seeded outdoor-like world for LiDAR simulation: a grid of city blocks
// separated by streets on a ground plane (z = 0), each block holding buildings
// (boxes; some blocks are courtyards: a ring of buildings round an open yard),
// with trees (cylinder trunk + sphere crown), poles (thin cylinders) and
// parked cars (boxes) along the kerbs. The world reuses SynthObject/Primitive:
// categories "building", "tree", "pole", "car"; the ground is background kFloor.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/base/config.h"
#include "core/synth/geometry.h"
#include "core/synth/trajectory.h"
#include "core/synth/types.h"

namespace higs::synth {

struct OutdoorWorldConfig {
  int blocks_x = 4;              // city blocks along x and y
  int blocks_y = 4;
  double block_size_m = 28.0;    // side of a block
  double street_width_m = 14.0;  // between blocks (and around the outside)
  double min_building_height_m = 5.0;
  double max_building_height_m = 24.0;
  double courtyard_prob = 0.3;
  double tree_spacing_m = 9.0;   // mean spacing along the kerbs
  double pole_prob = 0.5;        // per kerb slot without a tree
  double car_prob = 0.3;         // per kerb slot

  static OutdoorWorldConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
  double extent_m() const { return blocks_x * block_size_m + (blocks_x + 1) * street_width_m; }
};

struct OutdoorWorld {
  uint64_t seed = 0;
  OutdoorWorldConfig config;
  Eigen::Vector2d ground_min = Eigen::Vector2d::Zero();  // world xy extent of the ground
  Eigen::Vector2d ground_max = Eigen::Vector2d::Zero();
  std::vector<SynthObject> objects;
};

OutdoorWorld generate_outdoor_world(uint64_t seed, const OutdoorWorldConfig& config = {});

// Ground rectangle (kFloor, normal +z) plus the objects; free space z > 0.
SynthGeometry make_outdoor_geometry(const OutdoorWorld& world,
                                    const Eigen::Vector3d& ground_rgb = {0.35, 0.35, 0.36});

// A long smooth closed drive along the street centre lines: a rectangular loop
// around the inner blocks with circular-arc corners (radius corner_radius_m),
// sensor at height_m, x forward / y left / z up (T_world_sensor), constant
// speed_mps, num_poses poses at rate_hz.
struct StreetTrajectoryConfig {
  int num_poses = 200;
  double rate_hz = 10.0;
  double speed_mps = 8.0;
  double height_m = 1.8;
  double corner_radius_m = 5.0;

  static StreetTrajectoryConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

Trajectory street_trajectory(const OutdoorWorld& world, const StreetTrajectoryConfig& config);

}  // namespace higs::synth
