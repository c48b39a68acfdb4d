#include "core/synth/geometry.h"

#include <algorithm>
#include <cmath>

#include "core/synth/flat.h"
#include "core/synth/scene.h"

namespace higs::synth {
namespace {

using Eigen::Vector3d;

bool strictly_inside(const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
  return p.x() > lo.x() && p.x() < hi.x() && p.y() > lo.y() && p.y() < hi.y() && p.z() > lo.z() &&
         p.z() < hi.z();
}

// Axes spanned by a face perpendicular to `axis`, in increasing order.
void face_axes(int axis, int& u, int& v) {
  u = axis == 0 ? 1 : 0;
  v = axis == 2 ? 1 : 2;
}

}  // namespace

SynthGeometry make_indoor_geometry(const IndoorScene& scene, const BackgroundColors& colors) {
  SynthGeometry g;
  g.objects = scene.objects;
  g.free_space = FreeSpaceKind::kInsideBoxes;
  for (const auto& r : scene.rooms) {
    g.free_box_min.emplace_back(r.min.x(), r.min.y(), 0.0);
    g.free_box_max.emplace_back(r.max.x(), r.max.y(), r.height);
  }
  const size_t nb = g.free_box_min.size();
  // Boundary of the union of boxes: each face is cut along the other boxes'
  // bounds into cells; a cell belongs to the boundary unless its centre is
  // strictly inside another box, or an earlier box has the same face there
  // (coplanar duplicates, e.g. the shared floor of an L-shaped room).
  for (size_t i = 0; i < nb; ++i) {
    const Vector3d& lo = g.free_box_min[i];
    const Vector3d& hi = g.free_box_max[i];
    for (int axis = 0; axis < 3; ++axis) {
      for (int side = 0; side < 2; ++side) {
        const double plane = side == 0 ? lo[axis] : hi[axis];
        int u, v;
        face_axes(axis, u, v);
        std::vector<double> cu{lo[u], hi[u]}, cv{lo[v], hi[v]};
        for (size_t j = 0; j < nb; ++j) {
          if (j == i) continue;
          for (double c : {g.free_box_min[j][u], g.free_box_max[j][u]}) {
            if (c > lo[u] && c < hi[u]) cu.push_back(c);
          }
          for (double c : {g.free_box_min[j][v], g.free_box_max[j][v]}) {
            if (c > lo[v] && c < hi[v]) cv.push_back(c);
          }
        }
        std::sort(cu.begin(), cu.end());
        std::sort(cv.begin(), cv.end());
        cu.erase(std::unique(cu.begin(), cu.end()), cu.end());
        cv.erase(std::unique(cv.begin(), cv.end()), cv.end());
        for (size_t a = 0; a + 1 < cu.size(); ++a) {
          for (size_t b = 0; b + 1 < cv.size(); ++b) {
            Vector3d centre;
            centre[axis] = plane;
            centre[u] = 0.5 * (cu[a] + cu[a + 1]);
            centre[v] = 0.5 * (cv[b] + cv[b + 1]);
            bool keep = true;
            for (size_t j = 0; j < nb && keep; ++j) {
              if (j == i) continue;
              const Vector3d& lj = g.free_box_min[j];
              const Vector3d& hj = g.free_box_max[j];
              if (strictly_inside(centre, lj, hj)) keep = false;
              const double pj = side == 0 ? lj[axis] : hj[axis];
              if (j < i && pj == plane && centre[u] >= lj[u] && centre[u] <= hj[u] &&
                  centre[v] >= lj[v] && centre[v] <= hj[v]) {
                keep = false;
              }
            }
            if (!keep) continue;
            SurfaceRect r;
            r.axis = axis;
            r.plane = plane;
            r.normal_sign = side == 0 ? 1 : -1;  // faces into the box
            r.lo = Eigen::Vector2d(cu[a], cv[b]);
            r.hi = Eigen::Vector2d(cu[a + 1], cv[b + 1]);
            if (axis == 2 && side == 0) {
              r.background_id = kFloor;
              r.rgb = colors.floor;
            } else if (axis == 2 && !scene.rooms[i].is_doorway) {
              r.background_id = kCeiling;
              r.rgb = colors.ceiling;
            } else {
              r.background_id = kWall;
              r.rgb = colors.wall;
            }
            g.background.push_back(r);
          }
        }
      }
    }
  }
  return g;
}

bool inside_free_boxes(const SynthGeometry& g, const Vector3d& p) {
  for (size_t i = 0; i < g.free_box_min.size(); ++i) {
    const Vector3d& lo = g.free_box_min[i];
    const Vector3d& hi = g.free_box_max[i];
    if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) return true;
  }
  return false;
}

FlatScene flatten(const SynthGeometry& g) {
  FlatScene f;
  for (size_t k = 0; k < g.objects.size(); ++k) {
    const SynthObject& o = g.objects[k];
    FlatObject fo;
    Vector3d lo, hi;
    parts_aabb(o.parts, lo, hi);  // recomputed: the stored AABB may be stale after edits
    for (int a = 0; a < 3; ++a) {
      fo.lo[a] = lo[a];
      fo.hi[a] = hi[a];
    }
    fo.first_part = static_cast<int>(f.parts.size());
    fo.num_parts = static_cast<int>(o.parts.size());
    fo.instance_id = o.instance_id;
    for (const auto& p : o.parts) {
      FlatPart fp;
      fp.kind = p.kind;
      for (int a = 0; a < 3; ++a) fp.c[a] = p.center[a];
      fp.cos_yaw = std::cos(p.yaw_rad);
      fp.sin_yaw = std::sin(p.yaw_rad);
      if (p.kind == PrimitiveKind::kBox) {
        for (int a = 0; a < 3; ++a) fp.h[a] = p.half_extents[a];
      } else if (p.kind == PrimitiveKind::kCylinder) {
        fp.h[0] = fp.h[1] = p.radius;
        fp.h[2] = p.half_height;
      } else {
        fp.h[0] = fp.h[1] = fp.h[2] = p.radius;
      }
      fp.object = static_cast<int>(k);
      f.parts.push_back(fp);
    }
    f.objects.push_back(fo);
  }
  return f;
}

}  // namespace higs::synth
