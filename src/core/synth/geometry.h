// The synthetic world compiled for exact queries (SDF, ray casting, meshing):
// solid objects made of primitives plus background surfaces (room walls,
// floor, ceiling or an outdoor ground) as axis-aligned rectangles.
//
// Indoor: the free space is the union of the room boxes. Its boundary is cut
// into rectangles once (each box face minus the parts inside other boxes), so
// the SDF of the free space is exact on both sides and the renderer sees
// openings (doorways, the inner corner of an L) correctly.
// Outdoor: one ground rectangle (z = 0, normal +z); space above is free.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "core/synth/types.h"

namespace higs::synth {

// A rectangle in the plane x[axis] = plane, spanning [lo,hi] on the two other
// axes (in increasing axis order: axis 0 -> (y,z), 1 -> (x,z), 2 -> (x,y)).
// normal_sign (+1/-1) gives the side that faces free space.
struct SurfaceRect {
  int axis = 2;
  double plane = 0.0;
  int normal_sign = 1;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero();
  Eigen::Vector2d hi = Eigen::Vector2d::Zero();
  int background_id = kWall;  // a BackgroundId
  Eigen::Vector3d rgb = Eigen::Vector3d::Ones();
};

// How the sign of the background SDF is decided.
enum class FreeSpaceKind {
  kInsideBoxes,  // free = inside the union of `free_boxes` (indoor rooms)
  kAboveGround,  // free = z > ground_z (outdoor)
};

struct SynthGeometry {
  std::vector<SynthObject> objects;
  std::vector<SurfaceRect> background;
  FreeSpaceKind free_space = FreeSpaceKind::kInsideBoxes;
  std::vector<Eigen::Vector3d> free_box_min, free_box_max;  // kInsideBoxes
  double ground_z = 0.0;                                     // kAboveGround
};

// Default background colours (albedo in [0,1]).
struct BackgroundColors {
  Eigen::Vector3d wall{0.82, 0.80, 0.74};
  Eigen::Vector3d floor{0.55, 0.42, 0.30};
  Eigen::Vector3d ceiling{0.93, 0.93, 0.92};
};

// Compiles an indoor scene: walls/floor/ceiling rectangles of the union of
// its rooms (doorway tops are labelled kWall) and a copy of its objects.
SynthGeometry make_indoor_geometry(const IndoorScene& scene, const BackgroundColors& colors = {});

// True when p lies strictly inside one of the geometry's free boxes.
bool inside_free_boxes(const SynthGeometry& g, const Eigen::Vector3d& p);

}  // namespace higs::synth
