#include "core/synth/scene.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/synth/objects.h"
#include "core/synth/random.h"

namespace higs::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Oriented footprint rectangle with a vertical extent.
struct Footprint {
  Vector2d c = Vector2d::Zero();
  double yaw = 0.0;
  Vector2d half = Vector2d::Zero();
  double z0 = 0.0, z1 = 0.0;
};

// Separating-axis test of two oriented rectangles, each grown by `grow`.
bool obb_overlap(const Footprint& a, const Footprint& b, double grow) {
  const Vector2d axes[4] = {{std::cos(a.yaw), std::sin(a.yaw)}, {-std::sin(a.yaw), std::cos(a.yaw)},
                            {std::cos(b.yaw), std::sin(b.yaw)}, {-std::sin(b.yaw), std::cos(b.yaw)}};
  const Vector2d d = b.c - a.c;
  for (const auto& n : axes) {
    const double ra = (a.half.x() + grow) * std::abs(n.dot(axes[0])) +
                      (a.half.y() + grow) * std::abs(n.dot(axes[1]));
    const double rb = (b.half.x() + grow) * std::abs(n.dot(axes[2])) +
                      (b.half.y() + grow) * std::abs(n.dot(axes[3]));
    if (std::abs(n.dot(d)) >= ra + rb) return false;
  }
  return true;
}

bool z_overlap(const Footprint& a, const Footprint& b) {
  constexpr double kEps = 1e-6;  // objects resting on each other only touch
  return a.z0 < b.z1 - kEps && b.z0 < a.z1 - kEps;
}

// Footprint corners inside the (non-doorway) room box shrunk by margin.
bool inside_room(const Footprint& f, const Room& r, double margin) {
  const double c = std::cos(f.yaw), s = std::sin(f.yaw);
  const double ex = std::abs(c) * f.half.x() + std::abs(s) * f.half.y();
  const double ey = std::abs(s) * f.half.x() + std::abs(c) * f.half.y();
  return f.c.x() - ex >= r.min.x() + margin && f.c.x() + ex <= r.max.x() - margin &&
         f.c.y() - ey >= r.min.y() + margin && f.c.y() + ey <= r.max.y() - margin &&
         f.z1 <= r.height - 0.05;
}

struct Placed {
  SynthObject object;
  Footprint fp;
  ObjectTemplate tmpl;
};

class Generator {
 public:
  Generator(uint64_t seed, const IndoorSceneConfig& cfg) : cfg_(cfg), rng_(derive_seed(seed, 1)) {
    scene_.seed = seed;
  }

  IndoorScene run() {
    make_layout();
    std::vector<std::string> cats = cfg_.categories.empty() ? indoor_categories() : cfg_.categories;
    for (size_t i = cats.size(); i > 1; --i) {  // Fisher-Yates
      std::swap(cats[i - 1], cats[static_cast<size_t>(rng_.uniform_int(0, static_cast<int64_t>(i) - 1))]);
    }
    const int target = static_cast<int>(rng_.uniform_int(cfg_.min_objects, cfg_.max_objects));
    std::vector<std::string> seq;
    for (int i = 0; i < target; ++i) seq.push_back(cats[i % cats.size()]);
    // Furniture first, so that small things find their supports.
    std::stable_partition(seq.begin(), seq.end(),
                          [](const std::string& c) { return !category_info(c).on_support; });
    for (const auto& c : seq) try_place(c);
    for (int extra = 0; static_cast<int>(placed_.size()) < target && extra < 8 * target; ++extra) {
      try_place(cats[static_cast<size_t>(rng_.uniform_int(0, static_cast<int64_t>(cats.size()) - 1))]);
    }
    if (static_cast<int>(placed_.size()) < cfg_.min_objects) {
      throw Error("synthetic scene " + std::to_string(scene_.seed) + ": placed only " +
                  std::to_string(placed_.size()) + " objects, min_objects = " +
                  std::to_string(cfg_.min_objects) + " (rooms too small for the object count?)");
    }
    for (auto& p : placed_) scene_.objects.push_back(std::move(p.object));
    return scene_;
  }

 private:
  void make_layout() {
    const double u = rng_.uniform();
    const double h = rng_.uniform(cfg_.min_height_m, cfg_.max_height_m);
    const double w = rng_.uniform(cfg_.min_room_size_m, cfg_.max_room_size_m);
    const double d = rng_.uniform(cfg_.min_room_size_m, cfg_.max_room_size_m);
    auto room = [](double x0, double y0, double x1, double y1, double height, bool door = false) {
      Room r;
      r.min = Vector2d(x0, y0);
      r.max = Vector2d(x1, y1);
      r.height = height;
      r.is_doorway = door;
      return r;
    };
    if (u < cfg_.l_shape_prob) {
      // Union of a full-depth arm and a full-width arm.
      const double a = w * rng_.uniform(0.45, 0.7), b = d * rng_.uniform(0.45, 0.7);
      scene_.rooms = {room(0, 0, a, d, h), room(0, 0, w, b, h)};
    } else if (u < cfg_.l_shape_prob + cfg_.two_room_prob) {
      const double w2 = rng_.uniform(cfg_.min_room_size_m, cfg_.max_room_size_m);
      const double d2 = rng_.uniform(cfg_.min_room_size_m, cfg_.max_room_size_m);
      const double h2 = rng_.uniform(cfg_.min_height_m, cfg_.max_height_m);
      const double t = cfg_.wall_thickness_m, door = cfg_.door_width_m;
      const double need = door + 1.0;  // overlap along the shared wall
      const double yb = rng_.uniform(need - d2, d - need);
      const double lo = std::max(0.0, yb) + 0.5 + door / 2, hi = std::min(d, yb + d2) - 0.5 - door / 2;
      const double yc = rng_.uniform(lo, hi);
      // The doorway reaches 5 cm into both rooms so that the wall faces it
      // cuts are strictly inside it (see synth_geometry.cpp).
      scene_.rooms = {room(0, 0, w, d, h), room(w + t, yb, w + t + w2, yb + d2, h2),
                      room(w - 0.05, yc - door / 2, w + t + 0.05, yc + door / 2,
                           cfg_.door_height_m, true)};
    } else {
      scene_.rooms = {room(0, 0, w, d, h)};
    }
    if (rng_.bernoulli(0.5)) {  // join along y instead of x: swap the axes
      for (auto& r : scene_.rooms) {
        std::swap(r.min.x(), r.min.y());
        std::swap(r.max.x(), r.max.y());
      }
    }
    for (const auto& r : scene_.rooms) {
      if (!r.is_doorway) continue;
      Footprint f;  // keep-out in front of and through the doorway
      // The doorway is short along the axis that joins the rooms: keep that way clear.
      const bool join_x = (r.max.x() - r.min.x()) < (r.max.y() - r.min.y());
      const Vector2d grow = join_x ? Vector2d(cfg_.door_clearance_m, 0.1) : Vector2d(0.1, cfg_.door_clearance_m);
      f.c = (r.min + r.max) / 2;
      f.half = (r.max - r.min) / 2 + grow;
      f.z0 = 0;
      f.z1 = r.height;
      keep_out_.push_back(f);
    }
  }

  int pick_room() {
    double total = 0;
    for (const auto& r : scene_.rooms) total += r.is_doorway ? 0 : (r.max - r.min).prod();
    double u = rng_.uniform(0, total);
    for (size_t i = 0; i < scene_.rooms.size(); ++i) {
      const Room& r = scene_.rooms[i];
      if (r.is_doorway) continue;
      u -= (r.max - r.min).prod();
      if (u <= 0) return static_cast<int>(i);
    }
    return 0;
  }

  bool free_of_others(const Footprint& f, int ignore) const {
    for (const auto& k : keep_out_) {
      if (f.z0 < k.z1 && obb_overlap(f, k, 0.0)) return false;
    }
    for (size_t i = 0; i < placed_.size(); ++i) {
      if (static_cast<int>(i) == ignore) continue;
      if (z_overlap(f, placed_[i].fp) && obb_overlap(f, placed_[i].fp, cfg_.object_margin_m / 2)) return false;
    }
    return true;
  }

  // A floor pose for `t`: against a wall, beside a table (chairs), or anywhere.
  Footprint sample_floor_pose(const ObjectTemplate& t, const CategoryInfo& info, int& room) {
    Footprint f;
    f.half = t.half_footprint;
    f.z1 = t.height;
    room = pick_room();
    const Room& r = scene_.rooms[room];
    const double m = cfg_.wall_margin_m;
    if (info.against_wall) {
      const int wall = static_cast<int>(rng_.uniform_int(0, 3));
      const double hx = t.half_footprint.x(), hy = t.half_footprint.y();
      const bool vertical = wall < 2;  // walls x = min / x = max
      const double lo = (vertical ? r.min.y() : r.min.x()) + hy + m;
      const double hi = (vertical ? r.max.y() : r.max.x()) - hy - m;
      const double along = rng_.uniform(lo, std::max(lo, hi));
      if (wall == 0) { f.c = {r.min.x() + m + hx, along}; f.yaw = 0; }
      if (wall == 1) { f.c = {r.max.x() - m - hx, along}; f.yaw = kPi; }
      if (wall == 2) { f.c = {along, r.min.y() + m + hx}; f.yaw = kPi / 2; }
      if (wall == 3) { f.c = {along, r.max.y() - m - hx}; f.yaw = -kPi / 2; }
      return f;
    }
    std::vector<int> tables;
    for (size_t i = 0; i < placed_.size(); ++i) {
      const auto& c = placed_[i].object.category;
      if (c == "table" || c == "desk") tables.push_back(static_cast<int>(i));
    }
    if (t.category == "chair" && !tables.empty() && rng_.bernoulli(0.7)) {
      const Placed& tab = placed_[tables[static_cast<size_t>(rng_.uniform_int(0, static_cast<int64_t>(tables.size()) - 1))]];
      const int side = static_cast<int>(rng_.uniform_int(0, 3));
      const double ax = (side % 2 == 0) ? 1.0 : 0.0, sign = side < 2 ? 1.0 : -1.0;
      const double reach = (ax > 0 ? tab.fp.half.x() : tab.fp.half.y()) + t.half_footprint.x() +
                           cfg_.object_margin_m + rng_.uniform(0.02, 0.2);
      const double slide = rng_.uniform(-0.3, 0.3) * (ax > 0 ? tab.fp.half.y() : tab.fp.half.x());
      const Vector2d local = ax > 0 ? Vector2d(sign * reach, slide) : Vector2d(slide, sign * reach);
      const double c = std::cos(tab.fp.yaw), s = std::sin(tab.fp.yaw);
      f.c = tab.fp.c + Vector2d(c * local.x() - s * local.y(), s * local.x() + c * local.y());
      const Vector2d to_table = tab.fp.c - f.c;
      f.yaw = std::atan2(to_table.y(), to_table.x()) + rng_.uniform(-0.2, 0.2);
      room = room_containing(scene_, f.c.x(), f.c.y());
      if (room < 0) room = 0;
      return f;
    }
    f.c = Vector2d(rng_.uniform(r.min.x(), r.max.x()), rng_.uniform(r.min.y(), r.max.y()));
    f.yaw = rng_.uniform(-kPi, kPi);
    return f;
  }

  bool try_floor(const std::string& category, const CategoryInfo& info) {
    const ObjectTemplate t = build_object_template(category, rng_, false);
    for (int k = 0; k < cfg_.max_tries_per_object; ++k) {
      int room = 0;
      const Footprint f = sample_floor_pose(t, info, room);
      if (!inside_room(f, scene_.rooms[room], cfg_.wall_margin_m) || !free_of_others(f, -1)) continue;
      commit(t, f, -1, room);
      return true;
    }
    return false;
  }

  bool try_support(const std::string& category, const CategoryInfo& info) {
    const std::string allowed = std::string(",") + info.supports + ",";
    std::vector<int> cand;
    for (size_t i = 0; i < placed_.size(); ++i) {
      if (allowed.find("," + placed_[i].object.category + ",") != std::string::npos) cand.push_back(static_cast<int>(i));
    }
    if (cand.empty()) return false;
    const ObjectTemplate t = build_object_template(category, rng_, true);
    for (int k = 0; k < cfg_.max_tries_per_object; ++k) {
      const int si = cand[static_cast<size_t>(rng_.uniform_int(0, static_cast<int64_t>(cand.size()) - 1))];
      const Placed& sup = placed_[si];
      const bool monitor = category == "monitor";
      const double rel = monitor ? rng_.uniform(-0.2, 0.2)
                                 : kPi / 2 * static_cast<double>(rng_.uniform_int(0, 3)) + rng_.uniform(-0.3, 0.3);
      const double c = std::cos(rel), s = std::sin(rel);
      const double ex = std::abs(c) * t.half_footprint.x() + std::abs(s) * t.half_footprint.y();
      const double ey = std::abs(s) * t.half_footprint.x() + std::abs(c) * t.half_footprint.y();
      const double rx = sup.tmpl.top_half.x() - ex - 0.01, ry = sup.tmpl.top_half.y() - ey - 0.01;
      if (rx < 0 || ry < 0) continue;
      // Monitors stand in the back half of a desk, facing its front (+x).
      const double lx = monitor ? rng_.uniform(-rx, 0.0) : rng_.uniform(-rx, rx);
      const double ly = rng_.uniform(-ry, ry);
      const double cs = std::cos(sup.fp.yaw), ss = std::sin(sup.fp.yaw);
      Footprint f;
      f.c = sup.fp.c + Vector2d(cs * lx - ss * ly, ss * lx + cs * ly);
      f.yaw = sup.fp.yaw + rel;
      f.half = t.half_footprint;
      f.z0 = sup.fp.z0 + sup.tmpl.top_z;
      f.z1 = f.z0 + t.height;
      const int room = sup.object.room;
      if (f.z1 > scene_.rooms[room].height - 0.1 || !free_of_others(f, si)) continue;
      commit(t, f, si, room);
      return true;
    }
    return false;
  }

  void try_place(const std::string& category) {
    const CategoryInfo& info = category_info(category);
    if (info.on_support && (!info.on_floor || rng_.bernoulli(0.7))) {
      if (try_support(category, info)) return;
    }
    if (info.on_floor) try_floor(category, info);
  }

  void commit(const ObjectTemplate& t, const Footprint& f, int support, int room) {
    Placed p;
    p.tmpl = t;
    p.fp = f;
    SynthObject& o = p.object;
    o.instance_id = static_cast<int>(placed_.size());
    o.category = t.category;
    const auto& palette = color_palette();
    const auto& col = palette[static_cast<size_t>(rng_.uniform_int(0, static_cast<int64_t>(palette.size()) - 1))];
    o.color = col.name;
    o.rgb = col.rgb;
    o.parts = place_parts(t, f.c.x(), f.c.y(), f.z0, f.yaw);
    parts_aabb(o.parts, o.aabb_min, o.aabb_max);
    o.yaw_rad = std::remainder(f.yaw, 2 * kPi);
    o.support_id = support;
    o.room = room;
    placed_.push_back(std::move(p));
  }

  IndoorSceneConfig cfg_;
  Rng rng_;
  IndoorScene scene_;
  std::vector<Footprint> keep_out_;
  std::vector<Placed> placed_;
};

}  // namespace

const std::vector<std::string>& indoor_categories() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& c : category_table()) n.push_back(c.name);
    return n;
  }();
  return names;
}

IndoorScene generate_indoor_scene(uint64_t seed, const IndoorSceneConfig& config) {
  config.validate("indoor_scene");
  return Generator(seed, config).run();
}

void primitive_aabb(const Primitive& p, Vector3d& lo, Vector3d& hi) {
  Vector3d e;
  if (p.kind == PrimitiveKind::kBox) {
    const double c = std::abs(std::cos(p.yaw_rad)), s = std::abs(std::sin(p.yaw_rad));
    e = Vector3d(c * p.half_extents.x() + s * p.half_extents.y(),
                 s * p.half_extents.x() + c * p.half_extents.y(), p.half_extents.z());
  } else if (p.kind == PrimitiveKind::kCylinder) {
    e = Vector3d(p.radius, p.radius, p.half_height);
  } else {
    e = Vector3d::Constant(p.radius);
  }
  lo = p.center - e;
  hi = p.center + e;
}

void parts_aabb(const std::vector<Primitive>& parts, Vector3d& lo, Vector3d& hi) {
  lo = Vector3d::Constant(1e300);
  hi = Vector3d::Constant(-1e300);
  for (const auto& p : parts) {
    Vector3d a, b;
    primitive_aabb(p, a, b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
}

int room_containing(const IndoorScene& scene, double x, double y) {
  for (size_t i = 0; i < scene.rooms.size(); ++i) {
    const Room& r = scene.rooms[i];
    if (!r.is_doorway && x >= r.min.x() && x <= r.max.x() && y >= r.min.y() && y <= r.max.y()) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

}  // namespace higs::synth
