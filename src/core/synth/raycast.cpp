#include "core/synth/raycast.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <limits>

#include "core/synth/flat.h"
#include "core/base/tensor_check.h"

namespace higs::synth {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Hit {
  double t;
  int instance = kNoHit;
  int object = -1;
  double n[3] = {0, 0, 0};
};

// Slab interval of one axis; false when the ray misses the slab [lo,hi].
inline bool slab(double o, double d, double lo, double hi, double& t0, double& t1) {
  if (std::abs(d) < 1e-15) {
    t0 = -kInf;
    t1 = kInf;
    return o >= lo && o <= hi;
  }
  const double inv = 1.0 / d;
  const double a = (lo - o) * inv, b = (hi - o) * inv;
  t0 = std::min(a, b);
  t1 = std::max(a, b);
  return true;
}

// A ray with its reciprocal direction, computed once per ray for the many
// AABB tests of the BVH traversal.
struct Ray {
  const double* o;
  const double* d;
  double inv[3];
  explicit Ray(const double* o_, const double* d_) : o(o_), d(d_) {
    for (int k = 0; k < 3; ++k) inv[k] = std::abs(d[k]) < 1e-15 ? 0.0 : 1.0 / d[k];
  }
};

// Ray-AABB slab test (Kay & Kajiya 1986); entry distance or +inf.
inline double aabb_entry(const double lo[3], const double hi[3], const Ray& r, double t_min,
                         double t_max) {
  double enter = t_min, exit = t_max;
  for (int k = 0; k < 3; ++k) {
    if (r.inv[k] == 0.0) {  // parallel to the slab
      if (r.o[k] < lo[k] || r.o[k] > hi[k]) return kInf;
      continue;
    }
    const double a = (lo[k] - r.o[k]) * r.inv[k], b = (hi[k] - r.o[k]) * r.inv[k];
    enter = std::max(enter, std::min(a, b));
    exit = std::min(exit, std::max(a, b));
    if (enter > exit) return kInf;
  }
  return enter;
}

// Entry into one primitive (local frame); updates `hit` when closer.
void intersect_part(const FlatPart& p, const double o[3], const double d[3], double t_min,
                    Hit& hit) {
  double lo[3], ld[3];
  to_local(p, o, lo);
  ld[0] = p.cos_yaw * d[0] + p.sin_yaw * d[1];
  ld[1] = -p.sin_yaw * d[0] + p.cos_yaw * d[1];
  ld[2] = d[2];
  double t = kInf, n[3] = {0, 0, 0};
  if (p.kind == PrimitiveKind::kBox) {
    double enter = -kInf, exit = kInf;
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      double t0, t1;
      if (!slab(lo[k], ld[k], -p.h[k], p.h[k], t0, t1)) return;
      if (t0 > enter) {
        enter = t0;
        axis = k;
      }
      exit = std::min(exit, t1);
    }
    if (axis < 0 || enter > exit || enter <= t_min) return;
    t = enter;
    n[axis] = ld[axis] > 0 ? -1.0 : 1.0;
  } else if (p.kind == PrimitiveKind::kCylinder) {
    const double a = ld[0] * ld[0] + ld[1] * ld[1];
    const double b = lo[0] * ld[0] + lo[1] * ld[1];
    const double c = lo[0] * lo[0] + lo[1] * lo[1] - p.h[0] * p.h[0];
    double s0 = -kInf, s1 = kInf;
    if (a < 1e-15) {
      if (c > 0) return;
    } else {
      const double disc = b * b - a * c;
      if (disc < 0) return;
      const double sq = std::sqrt(disc);
      s0 = (-b - sq) / a;
      s1 = (-b + sq) / a;
    }
    double z0, z1;
    if (!slab(lo[2], ld[2], -p.h[2], p.h[2], z0, z1)) return;
    const double enter = std::max(s0, z0), exit = std::min(s1, z1);
    if (enter > exit || enter <= t_min) return;
    t = enter;
    if (s0 >= z0) {  // through the side
      const double r = 1.0 / p.h[0];
      n[0] = (lo[0] + t * ld[0]) * r;
      n[1] = (lo[1] + t * ld[1]) * r;
    } else {
      n[2] = ld[2] > 0 ? -1.0 : 1.0;
    }
  } else {
    const double b = lo[0] * ld[0] + lo[1] * ld[1] + lo[2] * ld[2];
    const double c = lo[0] * lo[0] + lo[1] * lo[1] + lo[2] * lo[2] - p.h[0] * p.h[0];
    const double disc = b * b - c;
    if (disc < 0) return;
    t = -b - std::sqrt(disc);
    if (t <= t_min) return;
    const double r = 1.0 / p.h[0];
    for (int k = 0; k < 3; ++k) n[k] = (lo[k] + t * ld[k]) * r;
  }
  if (t >= hit.t) return;
  hit.t = t;
  hit.object = p.object;
  // Local normal back to the world (rotate by +yaw).
  hit.n[0] = p.cos_yaw * n[0] - p.sin_yaw * n[1];
  hit.n[1] = p.sin_yaw * n[0] + p.cos_yaw * n[1];
  hit.n[2] = n[2];
}

}  // namespace

// Outside the unnamed namespace: RayCaster::Impl (declared in the header)
// holds these nodes.
struct BvhNode {
  double lo[3], hi[3];
  int left = -1, right = -1;  // children (interior)
  int first = 0, count = 0;   // range in order (leaf)
};

struct RayCaster::Impl {
  SynthGeometry geometry;
  RayAccel accel;
  FlatScene flat;
  std::vector<BvhNode> nodes;
  std::vector<int> order;  // object indices, leaf ranges point into it

  int build(int first, int count) {
    BvhNode node;
    for (int k = 0; k < 3; ++k) {
      node.lo[k] = kInf;
      node.hi[k] = -kInf;
    }
    double clo[3] = {kInf, kInf, kInf}, chi[3] = {-kInf, -kInf, -kInf};
    for (int i = first; i < first + count; ++i) {
      const FlatObject& o = flat.objects[order[i]];
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = std::min(node.lo[k], o.lo[k]);
        node.hi[k] = std::max(node.hi[k], o.hi[k]);
        const double c = 0.5 * (o.lo[k] + o.hi[k]);
        clo[k] = std::min(clo[k], c);
        chi[k] = std::max(chi[k], c);
      }
    }
    const int id = static_cast<int>(nodes.size());
    nodes.push_back(node);
    if (count <= 2) {
      nodes[id].first = first;
      nodes[id].count = count;
      return id;
    }
    // Median split along the longest axis of the centroid bounds.
    int axis = 0;
    for (int k = 1; k < 3; ++k) {
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    }
    const int mid = first + count / 2;
    std::nth_element(order.begin() + first, order.begin() + mid, order.begin() + first + count,
                     [&](int a, int b) {
                       const double ca = flat.objects[a].lo[axis] + flat.objects[a].hi[axis];
                       const double cb = flat.objects[b].lo[axis] + flat.objects[b].hi[axis];
                       return ca < cb || (ca == cb && a < b);
                     });
    const int l = build(first, mid - first);
    const int r = build(mid, first + count - mid);
    nodes[id].left = l;
    nodes[id].right = r;
    return id;
  }

  void object_parts(int obj, const double o[3], const double d[3], double t_min, Hit& hit) const {
    const FlatObject& fo = flat.objects[obj];
    for (int k = fo.first_part; k < fo.first_part + fo.num_parts; ++k) {
      intersect_part(flat.parts[k], o, d, t_min, hit);
    }
  }

  void objects(const double o[3], const double d[3], double t_min, Hit& hit) const {
    const Ray ray(o, d);
    if (accel == RayAccel::kBruteForce) {
      for (const auto& p : flat.parts) intersect_part(p, o, d, t_min, hit);
    } else if (accel == RayAccel::kAabbCulling) {
      for (int i = 0; i < static_cast<int>(flat.objects.size()); ++i) {
        const FlatObject& fo = flat.objects[i];
        if (aabb_entry(fo.lo, fo.hi, ray, t_min, hit.t) < hit.t) object_parts(i, o, d, t_min, hit);
      }
    } else if (!nodes.empty()) {
      int stack[64];
      int top = 0;
      if (aabb_entry(nodes[0].lo, nodes[0].hi, ray, t_min, hit.t) < hit.t) stack[top++] = 0;
      while (top > 0) {
        const BvhNode& n = nodes[stack[--top]];
        if (n.left < 0) {
          for (int i = n.first; i < n.first + n.count; ++i) {
            const FlatObject& fo = flat.objects[order[i]];
            if (aabb_entry(fo.lo, fo.hi, ray, t_min, hit.t) < hit.t) object_parts(order[i], o, d, t_min, hit);
          }
          continue;
        }
        const double tl = aabb_entry(nodes[n.left].lo, nodes[n.left].hi, ray, t_min, hit.t);
        const double tr = aabb_entry(nodes[n.right].lo, nodes[n.right].hi, ray, t_min, hit.t);
        // Push the far child first so the near one is searched first.
        const bool left_near = tl <= tr;
        const int near_id = left_near ? n.left : n.right, far_id = left_near ? n.right : n.left;
        const double t_near = std::min(tl, tr), t_far = std::max(tl, tr);
        if (t_far < hit.t) stack[top++] = far_id;
        if (t_near < hit.t) stack[top++] = near_id;
      }
    }
  }

  void background(const double o[3], const double d[3], double t_min, Hit& hit) const {
    for (const auto& r : geometry.background) {
      const double dn = d[r.axis];
      // Only the side facing free space is seen (rays enter solids only).
      if (dn * r.normal_sign >= 0) continue;
      const double t = (r.plane - o[r.axis]) / dn;
      if (t <= t_min || t >= hit.t) continue;
      const int u = r.axis == 0 ? 1 : 0, v = r.axis == 2 ? 1 : 2;
      const double pu = o[u] + t * d[u], pv = o[v] + t * d[v];
      constexpr double kEps = 1e-9;  // no cracks between neighbouring cells
      if (pu < r.lo.x() - kEps || pu > r.hi.x() + kEps || pv < r.lo.y() - kEps || pv > r.hi.y() + kEps) continue;
      hit.t = t;
      hit.object = -1;
      hit.instance = r.background_id;
      hit.n[0] = hit.n[1] = hit.n[2] = 0;
      hit.n[r.axis] = r.normal_sign;
    }
  }

  Hit cast_one(const double o[3], const double d[3], double t_max, double t_min) const {
    Hit hit;
    hit.t = t_max;
    background(o, d, t_min, hit);
    objects(o, d, t_min, hit);
    if (hit.object >= 0) hit.instance = flat.objects[hit.object].instance_id;
    if (hit.instance == kNoHit) hit.t = kInf;
    return hit;
  }
};

RayCaster::RayCaster(SynthGeometry geometry, RayAccel accel) : impl_(std::make_unique<Impl>()) {
  impl_->geometry = std::move(geometry);
  impl_->accel = accel;
  impl_->flat = flatten(impl_->geometry);
  const int n = static_cast<int>(impl_->flat.objects.size());
  for (int i = 0; i < n; ++i) impl_->order.push_back(i);
  if (n > 0) impl_->build(0, n);
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

const SynthGeometry& RayCaster::geometry() const { return impl_->geometry; }
RayAccel RayCaster::accel() const { return impl_->accel; }

void RayCaster::cast_raw(const double* origins, const double* dirs, int64_t n, double t_max,
                         double t_min, double* t, int32_t* instance, int32_t* object,
                         double* normal) const {
  for (int64_t i = 0; i < n; ++i) {
    const Hit h = impl_->cast_one(origins + 3 * i, dirs + 3 * i, t_max, t_min);
    t[i] = h.t;
    if (instance) instance[i] = h.instance;
    if (object) object[i] = h.object;
    if (normal) {
      for (int k = 0; k < 3; ++k) normal[3 * i + k] = h.n[k];
    }
  }
}

RayHits RayCaster::cast(const torch::Tensor& origins, const torch::Tensor& dirs, double t_max,
                        double t_min) const {
  check_tensor(origins, "origins", {-1, 3}, torch::kFloat32);
  check_tensor(dirs, "dirs", {origins.size(0), 3}, torch::kFloat32);
  const torch::Tensor o = origins.contiguous(), d = dirs.contiguous();
  const int64_t n = o.size(0);
  RayHits out;
  out.t = torch::empty({n}, torch::kFloat32);
  out.instance = torch::empty({n}, torch::kInt32);
  out.object = torch::empty({n}, torch::kInt32);
  out.normal = torch::empty({n, 3}, torch::kFloat32);
  const float* po = o.data_ptr<float>();
  const float* pd = d.data_ptr<float>();
  float* pt = out.t.data_ptr<float>();
  int32_t* pi = out.instance.data_ptr<int32_t>();
  int32_t* pj = out.object.data_ptr<int32_t>();
  float* pn = out.normal.data_ptr<float>();
  at::parallel_for(0, n, 256, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      double oi[3], di[3];
      double len = 0;
      for (int k = 0; k < 3; ++k) {
        oi[k] = po[3 * i + k];
        di[k] = pd[3 * i + k];
        len += di[k] * di[k];
      }
      len = std::sqrt(len);
      TORCH_CHECK(len > 0, "RayCaster::cast: zero direction at ray ", i);
      for (double& v : di) v /= len;
      const Hit h = impl_->cast_one(oi, di, t_max, t_min);
      pt[i] = static_cast<float>(h.t);
      pi[i] = h.instance;
      pj[i] = h.object;
      for (int k = 0; k < 3; ++k) pn[3 * i + k] = static_cast<float>(h.n[k]);
    }
  });
  return out;
}

}  // namespace higs::synth
