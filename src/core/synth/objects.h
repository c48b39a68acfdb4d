// Object templates of the indoor generator: each category built from
// primitives in a local frame (origin at the centre of the footprint on the
// supporting surface, front facing +x, up +z), with its footprint, height and
// (for furniture that carries things) its top surface.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/synth/random.h"
#include "core/synth/types.h"

namespace higs::synth {

struct CategoryInfo {
  const char* name;
  bool on_floor;        // may stand on the floor
  bool on_support;      // may stand on a support (table, desk, shelf, ...)
  bool is_support;      // carries objects on its top
  bool against_wall;    // placed with its back (-x) to a wall
  const char* supports; // comma-separated categories it may stand on
};

// The fixed category table (order = indoor_categories()).
const std::vector<CategoryInfo>& category_table();
const CategoryInfo& category_info(const std::string& name);  // throws higs::Error

struct NamedColor {
  const char* name;
  Eigen::Vector3d rgb;
};
// The fixed colour palette.
const std::vector<NamedColor>& color_palette();

struct ObjectTemplate {
  std::string category;
  std::vector<Primitive> parts;                     // local frame
  Eigen::Vector2d half_footprint = Eigen::Vector2d::Zero();  // covers all parts
  double height = 0.0;
  double top_z = 0.0;                               // support surface height (is_support)
  Eigen::Vector2d top_half = Eigen::Vector2d::Zero();  // support surface half extents
};

// Random instance of `category`; `on_support` selects the small variant
// (e.g. a table lamp instead of a floor lamp).
ObjectTemplate build_object_template(const std::string& category, Rng& rng, bool on_support);

// Parts of `tmpl` placed at world (x, y, base_z) with heading yaw_rad.
std::vector<Primitive> place_parts(const ObjectTemplate& tmpl, double x, double y, double base_z,
                                   double yaw_rad);

}  // namespace higs::synth
