// JSON reading/writing and validation of the outdoor world's configs.
#include "core/synth/outdoor.h"

namespace higs::synth {
OutdoorWorldConfig OutdoorWorldConfig::from_json(const Json& j, const std::string& path) {
  OutdoorWorldConfig c;
  ConfigReader r(j, path);
  r.get("blocks_x", c.blocks_x);
  r.get("blocks_y", c.blocks_y);
  r.get("block_size_m", c.block_size_m);
  r.get("street_width_m", c.street_width_m);
  r.get("min_building_height_m", c.min_building_height_m);
  r.get("max_building_height_m", c.max_building_height_m);
  r.get("courtyard_prob", c.courtyard_prob);
  r.get("tree_spacing_m", c.tree_spacing_m);
  r.get("pole_prob", c.pole_prob);
  r.get("car_prob", c.car_prob);
  r.finish();
  c.validate(path);
  return c;
}

Json OutdoorWorldConfig::to_json() const {
  return Json{{"blocks_x", blocks_x},
              {"blocks_y", blocks_y},
              {"block_size_m", block_size_m},
              {"street_width_m", street_width_m},
              {"min_building_height_m", min_building_height_m},
              {"max_building_height_m", max_building_height_m},
              {"courtyard_prob", courtyard_prob},
              {"tree_spacing_m", tree_spacing_m},
              {"pole_prob", pole_prob},
              {"car_prob", car_prob}};
}

void OutdoorWorldConfig::validate(const std::string& path) const {
  config_require(blocks_x >= 1, config_key_path(path, "blocks_x"), "must be >= 1", blocks_x);
  config_require(blocks_y >= 1, config_key_path(path, "blocks_y"), "must be >= 1", blocks_y);
  config_require(block_size_m >= 20, config_key_path(path, "block_size_m"), "must be >= 20 m", block_size_m);
  config_require(street_width_m >= 10, config_key_path(path, "street_width_m"),
                 "must be >= 10 m (pavement, parked cars and a free centre line)", street_width_m);
  config_require(min_building_height_m > 0, config_key_path(path, "min_building_height_m"), "must be > 0",
                 min_building_height_m);
  config_require(max_building_height_m >= min_building_height_m, config_key_path(path, "max_building_height_m"),
                 "must be >= min_building_height_m", max_building_height_m);
  config_require(courtyard_prob >= 0 && courtyard_prob <= 1, config_key_path(path, "courtyard_prob"),
                 "must be in [0,1]", courtyard_prob);
  config_require(tree_spacing_m >= 5, config_key_path(path, "tree_spacing_m"), "must be >= 5 m", tree_spacing_m);
  config_require(pole_prob >= 0 && pole_prob <= 1, config_key_path(path, "pole_prob"), "must be in [0,1]", pole_prob);
  config_require(car_prob >= 0 && car_prob <= 1, config_key_path(path, "car_prob"), "must be in [0,1]", car_prob);
}

StreetTrajectoryConfig StreetTrajectoryConfig::from_json(const Json& j, const std::string& path) {
  StreetTrajectoryConfig c;
  ConfigReader r(j, path);
  r.get("num_poses", c.num_poses);
  r.get("rate_hz", c.rate_hz);
  r.get("speed_mps", c.speed_mps);
  r.get("height_m", c.height_m);
  r.get("corner_radius_m", c.corner_radius_m);
  r.finish();
  c.validate(path);
  return c;
}

Json StreetTrajectoryConfig::to_json() const {
  return Json{{"num_poses", num_poses},
              {"rate_hz", rate_hz},
              {"speed_mps", speed_mps},
              {"height_m", height_m},
              {"corner_radius_m", corner_radius_m}};
}

void StreetTrajectoryConfig::validate(const std::string& path) const {
  config_require(num_poses > 0, config_key_path(path, "num_poses"), "must be > 0", num_poses);
  config_require(rate_hz > 0, config_key_path(path, "rate_hz"), "must be > 0", rate_hz);
  config_require(speed_mps >= 0, config_key_path(path, "speed_mps"), "must be >= 0", speed_mps);
  config_require(height_m > 0, config_key_path(path, "height_m"), "must be > 0", height_m);
  config_require(corner_radius_m > 0 && corner_radius_m <= 6, config_key_path(path, "corner_radius_m"),
                 "must be in (0, 6] m (inside the crossing)", corner_radius_m);
}

}  // namespace higs::synth
