// JSON reading/writing and validation of the RGB-D renderer's configs.
#include "core/synth/render.h"

namespace higs::synth {
namespace {


void require_rgb(const std::vector<double>& v, const std::string& key) {
  bool ok = v.size() == 3;
  for (double c : v) ok = ok && c >= 0 && c <= 1;
  config_require(ok, key, "must be 3 numbers in [0,1]", v);
}

Eigen::Vector3d vec3(const std::vector<double>& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

}  // namespace

DepthNoiseConfig DepthNoiseConfig::from_json(const Json& j, const std::string& path) {
  DepthNoiseConfig c;
  ConfigReader r(j, path);
  r.get("enabled", c.enabled);
  r.get("sigma_a_m", c.sigma_a_m);
  r.get("sigma_b_per_m", c.sigma_b_per_m);
  r.get("sigma_z0_m", c.sigma_z0_m);
  r.get("edge_threshold_m", c.edge_threshold_m);
  r.get("edge_threshold_rel", c.edge_threshold_rel);
  r.get("edge_dropout_prob", c.edge_dropout_prob);
  r.get("max_incidence_deg", c.max_incidence_deg);
  r.get("holes_per_frame", c.holes_per_frame);
  r.get("hole_min_radius_px", c.hole_min_radius_px);
  r.get("hole_max_radius_px", c.hole_max_radius_px);
  r.get("quantize_mm", c.quantize_mm);
  r.finish();
  c.validate(path);
  return c;
}

Json DepthNoiseConfig::to_json() const {
  return Json{{"enabled", enabled},
              {"sigma_a_m", sigma_a_m},
              {"sigma_b_per_m", sigma_b_per_m},
              {"sigma_z0_m", sigma_z0_m},
              {"edge_threshold_m", edge_threshold_m},
              {"edge_threshold_rel", edge_threshold_rel},
              {"edge_dropout_prob", edge_dropout_prob},
              {"max_incidence_deg", max_incidence_deg},
              {"holes_per_frame", holes_per_frame},
              {"hole_min_radius_px", hole_min_radius_px},
              {"hole_max_radius_px", hole_max_radius_px},
              {"quantize_mm", quantize_mm}};
}

void DepthNoiseConfig::validate(const std::string& path) const {
  config_require(sigma_a_m >= 0, config_key_path(path, "sigma_a_m"), "must be >= 0", sigma_a_m);
  config_require(sigma_b_per_m >= 0, config_key_path(path, "sigma_b_per_m"), "must be >= 0", sigma_b_per_m);
  config_require(edge_threshold_m >= 0, config_key_path(path, "edge_threshold_m"), "must be >= 0", edge_threshold_m);
  config_require(edge_threshold_rel >= 0, config_key_path(path, "edge_threshold_rel"), "must be >= 0",
                 edge_threshold_rel);
  config_require(edge_dropout_prob >= 0 && edge_dropout_prob <= 1, config_key_path(path, "edge_dropout_prob"),
                 "must be in [0,1]", edge_dropout_prob);
  config_require(max_incidence_deg > 0 && max_incidence_deg <= 90, config_key_path(path, "max_incidence_deg"),
                 "must be in (0,90]", max_incidence_deg);
  config_require(holes_per_frame >= 0, config_key_path(path, "holes_per_frame"), "must be >= 0", holes_per_frame);
  config_require(hole_min_radius_px > 0, config_key_path(path, "hole_min_radius_px"), "must be > 0",
                 hole_min_radius_px);
  config_require(hole_max_radius_px >= hole_min_radius_px, config_key_path(path, "hole_max_radius_px"),
                 "must be >= hole_min_radius_px", hole_max_radius_px);
}

RgbdRenderConfig RgbdRenderConfig::from_json(const Json& j, const std::string& path) {
  RgbdRenderConfig c;
  ConfigReader r(j, path);
  r.get("width", c.width);
  r.get("height", c.height);
  r.get("hfov_deg", c.hfov_deg);
  r.get("min_range_m", c.min_range_m);
  r.get("max_range_m", c.max_range_m);
  r.get("noise_seed", c.noise_seed);
  r.section("noise", c.noise);
  r.get("light_dir", c.light_dir);
  r.get("ambient", c.ambient);
  r.get("diffuse", c.diffuse);
  r.get("headlight", c.headlight);
  r.get("wall_rgb", c.wall_rgb);
  r.get("floor_rgb", c.floor_rgb);
  r.get("ceiling_rgb", c.ceiling_rgb);
  r.finish();
  c.validate(path);
  return c;
}

Json RgbdRenderConfig::to_json() const {
  return Json{{"width", width},         {"height", height},       {"hfov_deg", hfov_deg},
              {"min_range_m", min_range_m}, {"max_range_m", max_range_m},
              {"noise_seed", noise_seed},   {"noise", noise.to_json()},
              {"light_dir", light_dir},     {"ambient", ambient},     {"diffuse", diffuse},
              {"headlight", headlight},     {"wall_rgb", wall_rgb},   {"floor_rgb", floor_rgb},
              {"ceiling_rgb", ceiling_rgb}};
}

void RgbdRenderConfig::validate(const std::string& path) const {
  config_require(width > 0, config_key_path(path, "width"), "must be > 0", width);
  config_require(height > 0, config_key_path(path, "height"), "must be > 0", height);
  config_require(hfov_deg > 1 && hfov_deg < 179, config_key_path(path, "hfov_deg"), "must be in (1,179)", hfov_deg);
  config_require(min_range_m >= 0, config_key_path(path, "min_range_m"), "must be >= 0", min_range_m);
  config_require(max_range_m > min_range_m, config_key_path(path, "max_range_m"), "must be > min_range_m",
                 max_range_m);
  config_require(light_dir.size() == 3 &&
                     light_dir[0] * light_dir[0] + light_dir[1] * light_dir[1] + light_dir[2] * light_dir[2] > 0,
                 config_key_path(path, "light_dir"), "must be 3 numbers, not all zero", light_dir);
  config_require(ambient >= 0 && diffuse >= 0 && headlight >= 0, config_key_path(path, "ambient"),
                 "ambient, diffuse and headlight must be >= 0", ambient);
  require_rgb(wall_rgb, config_key_path(path, "wall_rgb"));
  require_rgb(floor_rgb, config_key_path(path, "floor_rgb"));
  require_rgb(ceiling_rgb, config_key_path(path, "ceiling_rgb"));
  noise.validate(config_key_path(path, "noise"));
}

BackgroundColors RgbdRenderConfig::background_colors() const {
  BackgroundColors c;
  c.wall = vec3(wall_rgb);
  c.floor = vec3(floor_rgb);
  c.ceiling = vec3(ceiling_rgb);
  return c;
}

}  // namespace higs::synth
