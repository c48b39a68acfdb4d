// Plain data types of the synthetic world, shared by the generator, the
// renderer, the semantics and the referring-expression generator.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace higs::synth {

inline constexpr double kPi = 3.14159265358979323846;

enum class PrimitiveKind { kBox, kCylinder, kSphere };

// A solid primitive, rotated about the world z axis by yaw_rad around `center`.
// Box: half_extents (x,y,z). Cylinder: radius, half_height, axis = z. Sphere: radius.
struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double half_height = 0.0;
  double yaw_rad = 0.0;
};

// The three primitive builders of the scene generators (indoor and outdoor).
inline Primitive make_box(const Eigen::Vector3d& center, const Eigen::Vector3d& half_extents,
                          double yaw_rad = 0.0) {
  Primitive p;
  p.kind = PrimitiveKind::kBox;
  p.center = center;
  p.half_extents = half_extents;
  p.yaw_rad = yaw_rad;
  return p;
}

inline Primitive make_cylinder(const Eigen::Vector3d& center, double radius, double half_height) {
  Primitive p;
  p.kind = PrimitiveKind::kCylinder;
  p.center = center;
  p.radius = radius;
  p.half_height = half_height;
  return p;
}

inline Primitive make_sphere(const Eigen::Vector3d& center, double radius) {
  Primitive p;
  p.kind = PrimitiveKind::kSphere;
  p.center = center;
  p.radius = radius;
  return p;
}

struct SynthObject {
  int instance_id = -1;   // >= 0, unique in the scene; pixels of this object carry it
  std::string category;   // "table", "chair", ...
  std::string color;      // "red", "blue", ...
  Eigen::Vector3d rgb = Eigen::Vector3d::Ones();  // albedo in [0,1]
  std::vector<Primitive> parts;
  Eigen::Vector3d aabb_min = Eigen::Vector3d::Zero();  // world frame
  Eigen::Vector3d aabb_max = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;   // facing direction of the object (front = +x rotated by yaw)
  int support_id = -1;    // instance id of the object it stands on, -1 = floor
  int room = 0;           // index of the room it is in
};

// Background classes carry instance ids below zero in renders.
enum BackgroundId : int { kNoHit = -1, kWall = -2, kFloor = -3, kCeiling = -4 };

// An axis-aligned room: floor at z = 0, ceiling at z = height.
struct Room {
  Eigen::Vector2d min = Eigen::Vector2d::Zero();
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  double height = 2.8;
  // A doorway: a short box through the wall between two rooms (its top is a
  // lintel, labelled wall); objects are never placed in it.
  bool is_doorway = false;
};

struct IndoorScene {
  uint64_t seed = 0;
  std::vector<Room> rooms;  // their union is the free space (L shapes, connected rooms)
  std::vector<SynthObject> objects;
};

// A referring expression with its target and anchors (Sr3D/Nr3D style).
struct Utterance {
  std::string text;
  std::string relation;     // "closest", "farthest", "next_to", "on", "under", "left_of",
                            // "right_of", "between", "biggest", "smallest"
  int target_id = -1;
  std::vector<int> anchor_ids;
  std::string split;        // "train", "val" or "test" (by scene seed)
};

}  // namespace higs::synth
