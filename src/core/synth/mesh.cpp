#include "core/synth/mesh.h"

#include <cmath>

namespace higs::synth {
namespace {

using Eigen::Vector3d;

class MeshBuilder {
 public:
  // Adds a vertex; returns its index.
  int64_t vertex(const Vector3d& p, const Vector3d& n, const Vector3d& rgb) {
    for (int k = 0; k < 3; ++k) {
      v_.push_back(static_cast<float>(p[k]));
      n_.push_back(static_cast<float>(n[k]));
      c_.push_back(static_cast<uint8_t>(std::lround(std::min(1.0, std::max(0.0, rgb[k])) * 255.0)));
    }
    return static_cast<int64_t>(v_.size() / 3 - 1);
  }

  // Triangle, flipped if needed so it is counter-clockwise seen from `outward`.
  void triangle(int64_t a, int64_t b, int64_t c, const Vector3d& outward, int label) {
    const Vector3d pa = pos(a), pb = pos(b), pc = pos(c);
    const Vector3d cr = (pb - pa).cross(pc - pa);
    if (cr.squaredNorm() < 1e-20) return;  // degenerate (sphere poles)
    if (cr.dot(outward) < 0) std::swap(b, c);
    f_.insert(f_.end(), {a, b, c});
    labels_.push_back(label);
  }

  // Flat quad p0..p3 (in order around its boundary) with normal n.
  void quad(const Vector3d p[4], const Vector3d& n, const Vector3d& rgb, int label) {
    int64_t id[4];
    for (int k = 0; k < 4; ++k) id[k] = vertex(p[k], n, rgb);
    triangle(id[0], id[1], id[2], n, label);
    triangle(id[0], id[2], id[3], n, label);
  }

  TriangleMesh finish() const {
    TriangleMesh m;
    const int64_t nv = static_cast<int64_t>(v_.size() / 3), nf = static_cast<int64_t>(f_.size() / 3);
    m.vertices = torch::from_blob(const_cast<float*>(v_.data()), {nv, 3}, torch::kFloat32).clone();
    m.normals = torch::from_blob(const_cast<float*>(n_.data()), {nv, 3}, torch::kFloat32).clone();
    m.colors = torch::from_blob(const_cast<uint8_t*>(c_.data()), {nv, 3}, torch::kUInt8).clone();
    m.faces = torch::from_blob(const_cast<int64_t*>(f_.data()), {nf, 3}, torch::kInt64).clone();
    return m;
  }

  torch::Tensor labels() const {
    return torch::from_blob(const_cast<int*>(labels_.data()), {static_cast<int64_t>(labels_.size())},
                            torch::kInt32).clone();
  }

 private:
  Vector3d pos(int64_t i) const { return Vector3d(v_[3 * i], v_[3 * i + 1], v_[3 * i + 2]); }
  std::vector<float> v_, n_;
  std::vector<uint8_t> c_;
  std::vector<int64_t> f_;
  std::vector<int> labels_;
};

// Local primitive frame -> world (rotation by yaw about z, then translation).
struct Pose {
  Vector3d c;
  double cs, sn;
  Vector3d point(const Vector3d& l) const {
    return Vector3d(c.x() + cs * l.x() - sn * l.y(), c.y() + sn * l.x() + cs * l.y(), c.z() + l.z());
  }
  Vector3d dir(const Vector3d& l) const {
    return Vector3d(cs * l.x() - sn * l.y(), sn * l.x() + cs * l.y(), l.z());
  }
};

void add_box(MeshBuilder& mb, const Primitive& p, const Pose& T, const Vector3d& rgb, int label) {
  const Vector3d h = p.half_extents;
  for (int axis = 0; axis < 3; ++axis) {
    for (int s : {-1, 1}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      Vector3d q[4];
      const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        Vector3d l;
        l[axis] = s * h[axis];
        l[u] = su[k] * h[u];
        l[v] = sv[k] * h[v];
        q[k] = T.point(l);
      }
      Vector3d n = Vector3d::Zero();
      n[axis] = s;
      mb.quad(q, T.dir(n), rgb, label);
    }
  }
}

void add_cylinder(MeshBuilder& mb, const Primitive& p, const Pose& T, const Vector3d& rgb, int label,
                  int seg) {
  const double r = p.radius, hh = p.half_height;
  for (int s : {-1, 1}) {  // caps
    const Vector3d n(0, 0, s);
    const int64_t centre = mb.vertex(T.point(Vector3d(0, 0, s * hh)), n, rgb);
    std::vector<int64_t> ring;
    for (int i = 0; i < seg; ++i) {
      const double a = 2 * kPi * i / seg;
      ring.push_back(mb.vertex(T.point(Vector3d(r * std::cos(a), r * std::sin(a), s * hh)), n, rgb));
    }
    for (int i = 0; i < seg; ++i) mb.triangle(centre, ring[i], ring[(i + 1) % seg], n, label);
  }
  std::vector<int64_t> lo, hi;
  std::vector<Vector3d> nrm;
  for (int i = 0; i < seg; ++i) {
    const double a = 2 * kPi * i / seg;
    const Vector3d n = T.dir(Vector3d(std::cos(a), std::sin(a), 0));
    nrm.push_back(n);
    lo.push_back(mb.vertex(T.point(Vector3d(r * std::cos(a), r * std::sin(a), -hh)), n, rgb));
    hi.push_back(mb.vertex(T.point(Vector3d(r * std::cos(a), r * std::sin(a), hh)), n, rgb));
  }
  for (int i = 0; i < seg; ++i) {
    const int j = (i + 1) % seg;
    const Vector3d n = (nrm[i] + nrm[j]).normalized();
    mb.triangle(lo[i], lo[j], hi[j], n, label);
    mb.triangle(lo[i], hi[j], hi[i], n, label);
  }
}

void add_sphere(MeshBuilder& mb, const Primitive& p, const Pose& T, const Vector3d& rgb, int label,
                int rings, int seg) {
  std::vector<std::vector<int64_t>> id(rings + 1, std::vector<int64_t>(seg));
  std::vector<std::vector<Vector3d>> nr(rings + 1, std::vector<Vector3d>(seg));
  for (int i = 0; i <= rings; ++i) {
    const double th = kPi * i / rings;  // polar angle from +z
    for (int j = 0; j < seg; ++j) {
      const double ph = 2 * kPi * j / seg;
      const Vector3d n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      nr[i][j] = n;
      id[i][j] = mb.vertex(p.center + p.radius * n, n, rgb);
    }
  }
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < seg; ++j) {
      const int k = (j + 1) % seg;
      const Vector3d n = (nr[i][j] + nr[i][k] + nr[i + 1][j] + nr[i + 1][k]).normalized();
      mb.triangle(id[i][j], id[i + 1][j], id[i + 1][k], n, label);
      mb.triangle(id[i][j], id[i + 1][k], id[i][k], n, label);
    }
  }
}

MeshBuilder build(const SynthGeometry& g, const MeshTessellation& tess) {
  MeshBuilder mb;
  for (const auto& r : g.background) {
    const int u = r.axis == 0 ? 1 : 0, v = r.axis == 2 ? 1 : 2;
    Vector3d q[4];
    const double cu[4] = {r.lo.x(), r.hi.x(), r.hi.x(), r.lo.x()};
    const double cv[4] = {r.lo.y(), r.lo.y(), r.hi.y(), r.hi.y()};
    for (int k = 0; k < 4; ++k) {
      q[k][r.axis] = r.plane;
      q[k][u] = cu[k];
      q[k][v] = cv[k];
    }
    Vector3d n = Vector3d::Zero();
    n[r.axis] = r.normal_sign;
    mb.quad(q, n, r.rgb, r.background_id);
  }
  for (const auto& o : g.objects) {
    for (const auto& p : o.parts) {
      const Pose T{p.center, std::cos(p.yaw_rad), std::sin(p.yaw_rad)};
      if (p.kind == PrimitiveKind::kBox) {
        add_box(mb, p, T, o.rgb, o.instance_id);
      } else if (p.kind == PrimitiveKind::kCylinder) {
        add_cylinder(mb, p, T, o.rgb, o.instance_id, tess.cylinder_segments);
      } else {
        add_sphere(mb, p, T, o.rgb, o.instance_id, tess.sphere_rings, tess.sphere_segments);
      }
    }
  }
  return mb;
}

}  // namespace

TriangleMesh geometry_mesh(const SynthGeometry& g, const MeshTessellation& tess) {
  return build(g, tess).finish();
}

TriangleMesh scene_mesh(const IndoorScene& scene, const MeshTessellation& tess) {
  return geometry_mesh(make_indoor_geometry(scene), tess);
}

torch::Tensor geometry_mesh_face_labels(const SynthGeometry& g, const MeshTessellation& tess) {
  return build(g, tess).labels();
}

}  // namespace higs::synth
