// JSON reading/writing and validation of TrajectoryConfig.
#include "core/synth/trajectory.h"

namespace higs::synth {

TrajectoryConfig TrajectoryConfig::from_json(const Json& j, const std::string& path) {
  TrajectoryConfig c;
  ConfigReader r(j, path);
  r.get("type", c.type);
  r.get("num_poses", c.num_poses);
  r.get("rate_hz", c.rate_hz);
  r.get("min_height_m", c.min_height_m);
  r.get("max_height_m", c.max_height_m);
  r.get("clearance_m", c.clearance_m);
  r.get("pitch_deg", c.pitch_deg);
  r.get("pitch_amplitude_deg", c.pitch_amplitude_deg);
  r.get("look_inward", c.look_inward);
  r.get("loops", c.loops);
  r.get("look_around_turns", c.look_around_turns);
  r.finish();
  c.validate(path);
  return c;
}

Json TrajectoryConfig::to_json() const {
  return Json{{"type", type},
              {"num_poses", num_poses},
              {"rate_hz", rate_hz},
              {"min_height_m", min_height_m},
              {"max_height_m", max_height_m},
              {"clearance_m", clearance_m},
              {"pitch_deg", pitch_deg},
              {"pitch_amplitude_deg", pitch_amplitude_deg},
              {"look_inward", look_inward},
              {"loops", loops},
              {"look_around_turns", look_around_turns}};
}

void TrajectoryConfig::validate(const std::string& path) const {
  const auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  config_require(type == "room_tour" || type == "look_around", key("type"),
                 "must be \"room_tour\" or \"look_around\"", type);
  config_require(num_poses > 0, key("num_poses"), "must be > 0", num_poses);
  config_require(rate_hz > 0, key("rate_hz"), "must be > 0", rate_hz);
  config_require(min_height_m > 0, key("min_height_m"), "must be > 0", min_height_m);
  config_require(max_height_m >= min_height_m, key("max_height_m"), "must be >= min_height_m",
                 max_height_m);
  config_require(clearance_m >= 0, key("clearance_m"), "must be >= 0", clearance_m);
  config_require(std::abs(pitch_deg) + std::abs(pitch_amplitude_deg) < 80, key("pitch_deg"),
                 "|pitch_deg| + |pitch_amplitude_deg| must be < 80", pitch_deg);
  config_require(look_inward >= 0 && look_inward <= 1, key("look_inward"), "must be in [0,1]",
                 look_inward);
  config_require(loops > 0, key("loops"), "must be > 0", loops);
}

}  // namespace higs::synth
