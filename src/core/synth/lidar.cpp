#include "core/synth/lidar.h"

#include <ATen/Parallel.h>

#include <cmath>

#include "core/synth/random.h"

namespace higs::synth {
LidarConfig LidarConfig::from_json(const Json& j, const std::string& path) {
  LidarConfig c;
  ConfigReader r(j, path);
  r.get("beams", c.beams);
  r.get("azimuth_steps", c.azimuth_steps);
  r.get("min_elevation_deg", c.min_elevation_deg);
  r.get("max_elevation_deg", c.max_elevation_deg);
  r.get("min_range_m", c.min_range_m);
  r.get("max_range_m", c.max_range_m);
  r.get("range_noise_m", c.range_noise_m);
  r.get("dropout_prob", c.dropout_prob);
  r.get("noise_seed", c.noise_seed);
  r.finish();
  c.validate(path);
  return c;
}

Json LidarConfig::to_json() const {
  return Json{{"beams", beams},
              {"azimuth_steps", azimuth_steps},
              {"min_elevation_deg", min_elevation_deg},
              {"max_elevation_deg", max_elevation_deg},
              {"min_range_m", min_range_m},
              {"max_range_m", max_range_m},
              {"range_noise_m", range_noise_m},
              {"dropout_prob", dropout_prob},
              {"noise_seed", noise_seed}};
}

void LidarConfig::validate(const std::string& path) const {
  config_require(beams >= 1, config_key_path(path, "beams"), "must be >= 1", beams);
  config_require(azimuth_steps >= 1, config_key_path(path, "azimuth_steps"), "must be >= 1", azimuth_steps);
  config_require(min_elevation_deg > -90 && min_elevation_deg <= max_elevation_deg,
                 config_key_path(path, "min_elevation_deg"), "must be in (-90, max_elevation_deg]", min_elevation_deg);
  config_require(max_elevation_deg < 90, config_key_path(path, "max_elevation_deg"), "must be < 90", max_elevation_deg);
  config_require(min_range_m >= 0, config_key_path(path, "min_range_m"), "must be >= 0", min_range_m);
  config_require(max_range_m > min_range_m, config_key_path(path, "max_range_m"), "must be > min_range_m", max_range_m);
  config_require(range_noise_m >= 0, config_key_path(path, "range_noise_m"), "must be >= 0", range_noise_m);
  config_require(dropout_prob >= 0 && dropout_prob < 1, config_key_path(path, "dropout_prob"), "must be in [0,1)",
                 dropout_prob);
}

LidarSimulator::LidarSimulator(SynthGeometry geometry, LidarConfig config, RayAccel accel)
    : config_(std::move(config)), caster_(std::move(geometry), accel) {
  config_.validate("lidar");
}

torch::Tensor LidarSimulator::beam_directions() const {
  const int nb = config_.beams, na = config_.azimuth_steps;
  torch::Tensor dirs = torch::empty({static_cast<int64_t>(nb) * na, 3}, torch::kFloat32);
  float* d = dirs.data_ptr<float>();
  for (int a = 0; a < na; ++a) {
    const double az = 2 * kPi * a / na;
    for (int b = 0; b < nb; ++b) {
      const double el = (nb == 1 ? config_.min_elevation_deg
                                 : config_.min_elevation_deg +
                                       (config_.max_elevation_deg - config_.min_elevation_deg) * b / (nb - 1)) *
                        kPi / 180;
      const int64_t i = static_cast<int64_t>(a) * nb + b;
      d[3 * i] = static_cast<float>(std::cos(el) * std::cos(az));
      d[3 * i + 1] = static_cast<float>(std::cos(el) * std::sin(az));
      d[3 * i + 2] = static_cast<float>(std::sin(el));
    }
  }
  return dirs;
}

Frame LidarSimulator::scan(const Eigen::Matrix4d& T_world_sensor, int64_t index,
                           double timestamp_s) const {
  const torch::Tensor dirs = beam_directions();
  const int64_t n = dirs.size(0);
  const float* ds = dirs.data_ptr<float>();
  const Eigen::Matrix3d R = T_world_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_world_sensor.topRightCorner<3, 1>();
  const uint64_t seed = derive_seed(config_.noise_seed, static_cast<uint64_t>(index));
  std::vector<double> range(n);
  std::vector<int32_t> inst(n);
  at::parallel_for(0, n, 512, [&](int64_t b, int64_t e) {
    const int64_t m = e - b;
    std::vector<double> o(3 * m), d(3 * m), th(m);
    for (int64_t i = 0; i < m; ++i) {
      const Eigen::Vector3d ds_i(ds[3 * (b + i)], ds[3 * (b + i) + 1], ds[3 * (b + i) + 2]);
      const Eigen::Vector3d dw = (R * ds_i).normalized();
      for (int k = 0; k < 3; ++k) {
        o[3 * i + k] = t[k];
        d[3 * i + k] = dw[k];
      }
    }
    caster_.cast_raw(o.data(), d.data(), m, config_.max_range_m, 1e-6, th.data(), inst.data() + b,
                     nullptr, nullptr);
    for (int64_t i = 0; i < m; ++i) {
      const int64_t j = b + i;
      double r = th[i];
      // Counter-based noise per beam: the same whatever the thread split.
      const uint64_t a = derive_seed(seed, static_cast<uint64_t>(j));
      const double u1 = 1.0 - unit_double(a), u2 = unit_double(splitmix64(a)), u3 = unit_double(splitmix64(a + 1));
      if (std::isfinite(r)) r += config_.range_noise_m * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
      const bool ok = std::isfinite(r) && r >= config_.min_range_m && r <= config_.max_range_m &&
                      u3 >= config_.dropout_prob;
      range[j] = ok ? r : -1.0;
    }
  });
  int64_t count = 0;
  for (double r : range) count += r > 0 ? 1 : 0;
  Frame f;
  f.index = index;
  f.timestamp_s = timestamp_s;
  f.sensor = SensorKind::kLidar;
  f.T_world_sensor = T_world_sensor;
  f.points = torch::empty({count, 3}, torch::kFloat32);
  f.instance = torch::empty({count}, torch::kInt32);
  float* p = f.points.data_ptr<float>();
  int32_t* id = f.instance.data_ptr<int32_t>();
  int64_t k = 0;
  for (int64_t j = 0; j < n; ++j) {
    if (range[j] <= 0) continue;
    for (int c = 0; c < 3; ++c) p[3 * k + c] = static_cast<float>(range[j] * ds[3 * j + c]);
    id[k++] = inst[j];
  }
  f.source = "synth-lidar:" + std::to_string(index);
  return f;
}

std::vector<Frame> LidarSimulator::scan(const Trajectory& trajectory) const {
  std::vector<Frame> frames;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const double ts = i < trajectory.timestamps_s.size() ? trajectory.timestamps_s[i] : 0.0;
    frames.push_back(scan(trajectory.T_world_cam[i], static_cast<int64_t>(i), ts));
  }
  return frames;
}

}  // namespace higs::synth
