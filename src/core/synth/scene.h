// Seeded procedural indoor scenes (docs/ARCHITECTURE.md): one box room, an
// L-shaped room (union of two overlapping boxes) or two rooms joined by a
// doorway, furnished with 8-20 objects of >= 12 categories built from
// primitives, standing on the floor or on other objects, never
// interpenetrating. Same seed and config -> the same scene on every machine.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/synth/types.h"

namespace higs::synth {

struct IndoorSceneConfig {
  int min_objects = 8;
  int max_objects = 20;
  double min_room_size_m = 4.0;  // each horizontal side of the scene's bounding box
  double max_room_size_m = 9.0;
  double min_height_m = 2.5;
  double max_height_m = 3.2;
  double l_shape_prob = 0.25;    // probability of an L-shaped room
  double two_room_prob = 0.25;   // probability of two rooms joined by a doorway
  double door_width_m = 1.0;
  double door_height_m = 2.1;
  double wall_thickness_m = 0.2;  // between two joined rooms
  double object_margin_m = 0.05;  // minimum gap between object bounding boxes
  double wall_margin_m = 0.03;    // minimum gap between objects and walls
  double door_clearance_m = 0.6;  // kept free in front of a doorway
  int max_tries_per_object = 200;
  // Categories to draw from (empty = all of indoor_categories()).
  std::vector<std::string> categories;

  static IndoorSceneConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// All categories the generator knows, in a fixed order.
const std::vector<std::string>& indoor_categories();

// The scene for `seed`. Objects get instance ids 0..K-1 in placement order;
// supported objects (support_id >= 0) are placed after their support.
// Throws higs::Error when the config is invalid.
IndoorScene generate_indoor_scene(uint64_t seed, const IndoorSceneConfig& config = {});

// World AABB of a primitive / of a list of primitives.
void primitive_aabb(const Primitive& p, Eigen::Vector3d& lo, Eigen::Vector3d& hi);
void parts_aabb(const std::vector<Primitive>& parts, Eigen::Vector3d& lo, Eigen::Vector3d& hi);

// Index of the first non-doorway room whose box contains (x,y), or -1.
int room_containing(const IndoorScene& scene, double x, double y);

}  // namespace higs::synth
