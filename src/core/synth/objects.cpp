#include "core/synth/objects.h"

#include <cmath>

#include "core/base/error.h"

namespace higs::synth {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Scalar spellings of the builders in synth/types.h, for the furniture tables below.
Primitive box(double cx, double cy, double cz, double hx, double hy, double hz) {
  return make_box(Vector3d(cx, cy, cz), Vector3d(hx, hy, hz));
}
Primitive cylinder(double cx, double cy, double cz, double r, double hh) {
  return make_cylinder(Vector3d(cx, cy, cz), r, hh);
}
Primitive sphere(double cx, double cy, double cz, double r) { return make_sphere(Vector3d(cx, cy, cz), r); }

// Four legs of side `s` under a rectangle of half extents (hx, hy), height h.
void add_legs(std::vector<Primitive>& parts, double hx, double hy, double s, double h) {
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      parts.push_back(box(sx * (hx - s), sy * (hy - s), h / 2, s / 2, s / 2, h / 2));
    }
  }
}

void build_table(ObjectTemplate& t, Rng& rng) {
  const double hx = rng.uniform(0.5, 0.9), hy = rng.uniform(0.3, 0.5), h = rng.uniform(0.70, 0.78);
  t.parts.push_back(box(0, 0, h - 0.02, hx, hy, 0.02));
  add_legs(t.parts, hx, hy, 0.05, h - 0.04);
  t.half_footprint = Vector2d(hx, hy);
  t.height = t.top_z = h;
  t.top_half = Vector2d(hx, hy);
}

void build_desk(ObjectTemplate& t, Rng& rng) {
  const double hx = rng.uniform(0.3, 0.4), hy = rng.uniform(0.6, 0.8), h = rng.uniform(0.72, 0.78);
  t.parts.push_back(box(0, 0, h - 0.02, hx, hy, 0.02));
  for (int s : {-1, 1}) t.parts.push_back(box(0, s * (hy - 0.02), (h - 0.04) / 2, hx, 0.02, (h - 0.04) / 2));
  t.parts.push_back(box(0.02, hy - 0.25, h - 0.14, hx - 0.04, 0.2, 0.1));  // drawer block
  t.half_footprint = Vector2d(hx, hy);
  t.height = t.top_z = h;
  t.top_half = Vector2d(hx, hy);
}

void build_chair(ObjectTemplate& t, Rng& rng) {
  const double s = rng.uniform(0.21, 0.25), seat = rng.uniform(0.43, 0.48);
  const double back = rng.uniform(0.35, 0.5);
  t.parts.push_back(box(0, 0, seat - 0.02, s, s, 0.02));
  add_legs(t.parts, s, s, 0.04, seat - 0.04);
  t.parts.push_back(box(-s + 0.02, 0, seat + back / 2, 0.02, s, back / 2));  // backrest
  t.half_footprint = Vector2d(s, s);
  t.height = seat + back;
}

void build_stool(ObjectTemplate& t, Rng& rng) {
  const double r = rng.uniform(0.15, 0.2), h = rng.uniform(0.45, 0.7);
  t.parts.push_back(cylinder(0, 0, 0.01, r, 0.01));                // foot plate
  t.parts.push_back(cylinder(0, 0, h / 2, 0.03, h / 2 - 0.03));    // column
  t.parts.push_back(cylinder(0, 0, h - 0.025, r, 0.025));          // seat
  t.half_footprint = Vector2d(r, r);
  t.height = h;
}

void build_sofa(ObjectTemplate& t, Rng& rng) {
  const double hx = rng.uniform(0.4, 0.48), hy = rng.uniform(0.8, 1.1);
  const double seat = rng.uniform(0.4, 0.45), back = rng.uniform(0.8, 0.9), arm = 0.18;
  t.parts.push_back(box(0.05, 0, seat / 2, hx - 0.05, hy - arm, seat / 2));          // seat
  t.parts.push_back(box(-hx + 0.1, 0, back / 2, 0.1, hy - arm, back / 2));           // back
  for (int s : {-1, 1}) t.parts.push_back(box(0, s * (hy - arm / 2), 0.3, hx, arm / 2, 0.3));
  t.half_footprint = Vector2d(hx, hy);
  t.height = back;
}

void build_bed(ObjectTemplate& t, Rng& rng) {
  const double hx = rng.uniform(0.95, 1.05), hy = rng.uniform(0.45, 0.8);
  t.parts.push_back(box(0, 0, 0.175, hx, hy, 0.175));                     // frame
  t.parts.push_back(box(0.04, 0, 0.45, hx - 0.1, hy - 0.04, 0.1));        // mattress
  t.parts.push_back(box(-hx + 0.04, 0, 0.5, 0.04, hy, 0.5));              // headboard
  t.parts.push_back(box(-hx + 0.28, 0, 0.6, 0.15, hy * 0.7, 0.05));       // pillow
  t.half_footprint = Vector2d(hx, hy);
  t.height = 1.0;
}

void build_shelf(ObjectTemplate& t, Rng& rng) {
  const double hx = rng.uniform(0.15, 0.2), hy = rng.uniform(0.3, 0.6), h = rng.uniform(1.4, 2.0);
  const double w = 0.02;
  for (int s : {-1, 1}) t.parts.push_back(box(0, s * (hy - w), h / 2, hx, w, h / 2));  // sides
  t.parts.push_back(box(-hx + w / 2, 0, h / 2, w / 2, hy - 2 * w, h / 2));            // back
  const int boards = static_cast<int>(rng.uniform_int(3, 5));
  for (int i = 0; i <= boards; ++i) {
    const double z = i == 0 ? w : (i == boards ? h - w : h * i / boards);
    t.parts.push_back(box(w / 2, 0, z, hx - w / 2, hy - 2 * w, w));
  }
  t.half_footprint = Vector2d(hx, hy);
  t.height = t.top_z = h;
  t.top_half = Vector2d(hx, hy);
}

void build_cabinet(ObjectTemplate& t, double hx, double hy, double h) {
  t.parts.push_back(box(-0.02, 0, h / 2, hx - 0.02, hy, h / 2));
  t.parts.push_back(box(hx - 0.01, 0, h * 0.8, 0.01, hy * 0.3, 0.015));  // handle
  t.half_footprint = Vector2d(hx, hy);
  t.height = t.top_z = h;
  t.top_half = Vector2d(hx - 0.04, hy);
}

void build_lamp(ObjectTemplate& t, Rng& rng, bool on_support) {
  const double pole = on_support ? rng.uniform(0.25, 0.4) : rng.uniform(1.2, 1.5);
  const double base_r = on_support ? 0.08 : 0.14, shade_r = on_support ? 0.12 : 0.2;
  const double shade_h = on_support ? 0.18 : 0.3;
  t.parts.push_back(cylinder(0, 0, 0.015, base_r, 0.015));
  t.parts.push_back(cylinder(0, 0, 0.03 + pole / 2, 0.012, pole / 2));
  t.parts.push_back(cylinder(0, 0, 0.03 + pole + shade_h / 2, shade_r, shade_h / 2));
  t.half_footprint = Vector2d(shade_r, shade_r);
  t.height = 0.03 + pole + shade_h;
}

void build_monitor(ObjectTemplate& t, Rng& rng) {
  const double hy = rng.uniform(0.24, 0.32), hz = rng.uniform(0.15, 0.2), neck = 0.12;
  t.parts.push_back(box(0, 0, 0.01, 0.08, 0.1, 0.01));                   // foot
  t.parts.push_back(box(-0.02, 0, 0.02 + neck / 2, 0.015, 0.02, neck / 2));
  t.parts.push_back(box(0, 0, 0.02 + neck + hz, 0.02, hy, hz));          // screen faces +x
  t.half_footprint = Vector2d(0.08, hy);
  t.height = 0.02 + neck + 2 * hz;
}

void build_box(ObjectTemplate& t, Rng& rng, bool on_support) {
  const double s = on_support ? 0.6 : 1.0;
  const double hx = s * rng.uniform(0.1, 0.25), hy = s * rng.uniform(0.1, 0.25);
  const double hz = s * rng.uniform(0.08, 0.22);
  t.parts.push_back(box(0, 0, hz, hx, hy, hz));
  t.half_footprint = Vector2d(hx, hy);
  t.height = 2 * hz;
}

void build_trash_can(ObjectTemplate& t, Rng& rng) {
  const double r = rng.uniform(0.13, 0.2), h = rng.uniform(0.3, 0.5);
  t.parts.push_back(cylinder(0, 0, h / 2, r, h / 2));
  t.parts.push_back(cylinder(0, 0, h + 0.01, r + 0.01, 0.01));  // rim
  t.half_footprint = Vector2d(r + 0.01, r + 0.01);
  t.height = h + 0.02;
}

void build_plant_pot(ObjectTemplate& t, Rng& rng, bool on_support) {
  const double s = on_support ? 0.5 : 1.0;
  const double r = s * rng.uniform(0.12, 0.2), h = s * rng.uniform(0.22, 0.35);
  const double leaf = s * rng.uniform(0.2, 0.3);
  t.parts.push_back(cylinder(0, 0, h / 2, r, h / 2));
  t.parts.push_back(sphere(0, 0, h + leaf * 0.8, leaf));
  const double half = std::max(r, leaf);
  t.half_footprint = Vector2d(half, half);
  t.height = h + leaf * 1.8;
}

void build_vase(ObjectTemplate& t, Rng& rng) {
  const double r = rng.uniform(0.05, 0.08), h = rng.uniform(0.18, 0.3);
  t.parts.push_back(sphere(0, 0, r * 1.3, r * 1.3));               // belly
  t.parts.push_back(cylinder(0, 0, r * 1.3 + h / 2, r * 0.6, h / 2));  // neck
  t.half_footprint = Vector2d(r * 1.3, r * 1.3);
  t.height = r * 1.3 + h;
}

void build_ball(ObjectTemplate& t, Rng& rng) {
  const double r = rng.uniform(0.1, 0.2);
  t.parts.push_back(sphere(0, 0, r, r));
  t.half_footprint = Vector2d(r, r);
  t.height = 2 * r;
}

}  // namespace

const std::vector<CategoryInfo>& category_table() {
  // name, on_floor, on_support, is_support, against_wall, supports
  static const std::vector<CategoryInfo> table = {
      {"table", true, false, true, false, ""},
      {"chair", true, false, false, false, ""},
      {"sofa", true, false, false, true, ""},
      {"bed", true, false, false, true, ""},
      {"shelf", true, false, true, true, ""},
      {"cabinet", true, false, true, true, ""},
      {"desk", true, false, true, true, ""},
      {"nightstand", true, false, true, true, ""},
      {"stool", true, false, false, false, ""},
      {"lamp", true, true, false, false, "table,desk,nightstand,cabinet"},
      {"monitor", false, true, false, false, "desk,table"},
      {"box", true, true, false, false, "shelf,cabinet,table,desk"},
      {"trash_can", true, false, false, false, ""},
      {"plant_pot", true, true, false, false, "table,cabinet,shelf,nightstand"},
      {"vase", false, true, false, false, "table,cabinet,shelf,nightstand"},
      {"ball", true, false, false, false, ""},
  };
  return table;
}

const CategoryInfo& category_info(const std::string& name) {
  for (const auto& c : category_table()) {
    if (name == c.name) return c;
  }
  throw Error("unknown synthetic object category '" + name + "'");
}

const std::vector<NamedColor>& color_palette() {
  static const std::vector<NamedColor> palette = {
      {"red", {0.80, 0.15, 0.15}},    {"green", {0.20, 0.60, 0.25}},
      {"blue", {0.15, 0.30, 0.80}},   {"yellow", {0.90, 0.80, 0.15}},
      {"orange", {0.95, 0.50, 0.10}}, {"purple", {0.50, 0.20, 0.60}},
      {"pink", {0.95, 0.55, 0.70}},   {"brown", {0.45, 0.28, 0.15}},
      {"black", {0.08, 0.08, 0.08}},  {"white", {0.95, 0.95, 0.95}},
      {"gray", {0.50, 0.50, 0.50}},   {"teal", {0.10, 0.55, 0.55}},
  };
  return palette;
}

ObjectTemplate build_object_template(const std::string& category, Rng& rng, bool on_support) {
  ObjectTemplate t;
  t.category = category;
  if (category == "table") build_table(t, rng);
  else if (category == "desk") build_desk(t, rng);
  else if (category == "chair") build_chair(t, rng);
  else if (category == "stool") build_stool(t, rng);
  else if (category == "sofa") build_sofa(t, rng);
  else if (category == "bed") build_bed(t, rng);
  else if (category == "shelf") build_shelf(t, rng);
  else if (category == "cabinet") {
    // Separate statements: argument evaluation order is unspecified in C++.
    const double hx = rng.uniform(0.22, 0.3), hy = rng.uniform(0.3, 0.6), h = rng.uniform(0.8, 1.1);
    build_cabinet(t, hx, hy, h);
  } else if (category == "nightstand") {
    const double hx = rng.uniform(0.18, 0.22), hy = rng.uniform(0.2, 0.25), h = rng.uniform(0.5, 0.6);
    build_cabinet(t, hx, hy, h);
  } else if (category == "lamp") build_lamp(t, rng, on_support);
  else if (category == "monitor") build_monitor(t, rng);
  else if (category == "box") build_box(t, rng, on_support);
  else if (category == "trash_can") build_trash_can(t, rng);
  else if (category == "plant_pot") build_plant_pot(t, rng, on_support);
  else if (category == "vase") build_vase(t, rng);
  else if (category == "ball") build_ball(t, rng);
  else throw Error("unknown synthetic object category '" + category + "'");
  return t;
}

std::vector<Primitive> place_parts(const ObjectTemplate& tmpl, double x, double y, double base_z,
                                   double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  std::vector<Primitive> out = tmpl.parts;
  for (auto& p : out) {
    const Vector3d l = p.center;
    p.center = Vector3d(x + c * l.x() - s * l.y(), y + s * l.x() + c * l.y(), base_z + l.z());
    p.yaw_rad += yaw_rad;
  }
  return out;
}

}  // namespace higs::synth
