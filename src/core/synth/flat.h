// Flat, cache-friendly copy of a SynthGeometry for the SDF and the ray
// caster (internal to the synthetic world; not part of its public API).
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/synth/geometry.h"

namespace higs::synth {

struct FlatPart {
  PrimitiveKind kind;
  double c[3];       // centre
  double cos_yaw, sin_yaw;
  double h[3];       // box half extents; cylinder (r, r, half_height); sphere (r, r, r)
  int object;        // index into the geometry's objects
};

struct FlatObject {
  double lo[3], hi[3];  // world AABB
  int first_part, num_parts;
  int instance_id;
};

struct FlatScene {
  std::vector<FlatPart> parts;
  std::vector<FlatObject> objects;
};

FlatScene flatten(const SynthGeometry& g);

// World point -> primitive frame (translate, then rotate by -yaw about z).
inline void to_local(const FlatPart& p, const double x[3], double l[3]) {
  const double dx = x[0] - p.c[0], dy = x[1] - p.c[1];
  l[0] = p.cos_yaw * dx + p.sin_yaw * dy;
  l[1] = -p.sin_yaw * dx + p.cos_yaw * dy;
  l[2] = x[2] - p.c[2];
}

// Exact SDFs after Inigo Quilez, https://iquilezles.org/articles/distfunctions/
// (sdBox, sdCappedCylinder with a vertical axis, sdSphere).
inline double flat_part_sdf(const FlatPart& p, const double x[3]) {
  double l[3];
  to_local(p, x, l);
  if (p.kind == PrimitiveKind::kBox) {
    const double qx = std::abs(l[0]) - p.h[0], qy = std::abs(l[1]) - p.h[1],
                 qz = std::abs(l[2]) - p.h[2];
    const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0), oz = std::max(qz, 0.0);
    return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max(qx, std::max(qy, qz)), 0.0);
  }
  if (p.kind == PrimitiveKind::kCylinder) {
    const double dr = std::sqrt(l[0] * l[0] + l[1] * l[1]) - p.h[0];
    const double dz = std::abs(l[2]) - p.h[2];
    const double or_ = std::max(dr, 0.0), oz = std::max(dz, 0.0);
    return std::min(std::max(dr, dz), 0.0) + std::sqrt(or_ * or_ + oz * oz);
  }
  return std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]) - p.h[0];
}

// Euclidean distance from x to an AABB (0 inside): a lower bound of the
// distance to anything inside it.
inline double aabb_distance(const double lo[3], const double hi[3], const double x[3]) {
  double s = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max(std::max(lo[k] - x[k], x[k] - hi[k]), 0.0);
    s += d * d;
  }
  return std::sqrt(s);
}

// Unsigned distance from x to a background rectangle.
inline double rect_distance(const SurfaceRect& r, const double x[3]) {
  const int u = r.axis == 0 ? 1 : 0, v = r.axis == 2 ? 1 : 2;
  const double dn = x[r.axis] - r.plane;
  const double du = std::max(std::max(r.lo.x() - x[u], x[u] - r.hi.x()), 0.0);
  const double dv = std::max(std::max(r.lo.y() - x[v], x[v] - r.hi.y()), 0.0);
  return std::sqrt(dn * dn + du * du + dv * dv);
}

}  // namespace higs::synth
