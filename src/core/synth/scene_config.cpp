// JSON reading/writing and validation of IndoorSceneConfig.
#include <algorithm>

#include "core/synth/objects.h"
#include "core/synth/scene.h"

namespace higs::synth {

IndoorSceneConfig IndoorSceneConfig::from_json(const Json& j, const std::string& path) {
  IndoorSceneConfig c;
  ConfigReader r(j, path);
  r.get("min_objects", c.min_objects);
  r.get("max_objects", c.max_objects);
  r.get("min_room_size_m", c.min_room_size_m);
  r.get("max_room_size_m", c.max_room_size_m);
  r.get("min_height_m", c.min_height_m);
  r.get("max_height_m", c.max_height_m);
  r.get("l_shape_prob", c.l_shape_prob);
  r.get("two_room_prob", c.two_room_prob);
  r.get("door_width_m", c.door_width_m);
  r.get("door_height_m", c.door_height_m);
  r.get("wall_thickness_m", c.wall_thickness_m);
  r.get("object_margin_m", c.object_margin_m);
  r.get("wall_margin_m", c.wall_margin_m);
  r.get("door_clearance_m", c.door_clearance_m);
  r.get("max_tries_per_object", c.max_tries_per_object);
  r.get("categories", c.categories);
  r.finish();
  c.validate(path);
  return c;
}

Json IndoorSceneConfig::to_json() const {
  return Json{{"min_objects", min_objects},
              {"max_objects", max_objects},
              {"min_room_size_m", min_room_size_m},
              {"max_room_size_m", max_room_size_m},
              {"min_height_m", min_height_m},
              {"max_height_m", max_height_m},
              {"l_shape_prob", l_shape_prob},
              {"two_room_prob", two_room_prob},
              {"door_width_m", door_width_m},
              {"door_height_m", door_height_m},
              {"wall_thickness_m", wall_thickness_m},
              {"object_margin_m", object_margin_m},
              {"wall_margin_m", wall_margin_m},
              {"door_clearance_m", door_clearance_m},
              {"max_tries_per_object", max_tries_per_object},
              {"categories", categories}};
}

void IndoorSceneConfig::validate(const std::string& path) const {
  const auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  config_require(min_objects >= 0, key("min_objects"), "must be >= 0", min_objects);
  config_require(max_objects >= min_objects, key("max_objects"), "must be >= min_objects", max_objects);
  config_require(min_room_size_m >= 2.0, key("min_room_size_m"), "must be >= 2 m", min_room_size_m);
  config_require(max_room_size_m >= min_room_size_m, key("max_room_size_m"),
                 "must be >= min_room_size_m", max_room_size_m);
  config_require(min_height_m > door_height_m, key("min_height_m"), "must exceed door_height_m",
                 min_height_m);
  config_require(max_height_m >= min_height_m, key("max_height_m"), "must be >= min_height_m",
                 max_height_m);
  config_require(l_shape_prob >= 0 && l_shape_prob <= 1, key("l_shape_prob"), "must be in [0,1]",
                 l_shape_prob);
  config_require(two_room_prob >= 0 && l_shape_prob + two_room_prob <= 1, key("two_room_prob"),
                 "must be >= 0 with l_shape_prob + two_room_prob <= 1", two_room_prob);
  config_require(door_width_m > 0.3 && door_width_m + 2.0 <= min_room_size_m, key("door_width_m"),
                 "must be in (0.3, min_room_size_m - 2]", door_width_m);
  config_require(door_height_m > 1.0, key("door_height_m"), "must be > 1 m", door_height_m);
  config_require(wall_thickness_m > 0, key("wall_thickness_m"), "must be > 0", wall_thickness_m);
  config_require(object_margin_m >= 0, key("object_margin_m"), "must be >= 0", object_margin_m);
  config_require(wall_margin_m >= 0, key("wall_margin_m"), "must be >= 0", wall_margin_m);
  config_require(door_clearance_m >= 0, key("door_clearance_m"), "must be >= 0", door_clearance_m);
  config_require(max_tries_per_object > 0, key("max_tries_per_object"), "must be > 0",
                 max_tries_per_object);
  const auto& known = indoor_categories();
  for (const auto& c : categories) {
    config_require(std::find(known.begin(), known.end(), c) != known.end(), key("categories"),
                   "unknown category '" + c + "'", categories);
  }
}

}  // namespace higs::synth
