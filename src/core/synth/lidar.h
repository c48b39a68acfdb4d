// Spinning multi-beam LiDAR on the exact ray caster (Velodyne-HDL-32-like by
// default: 32 beams evenly spaced in elevation from -30 to +10 degrees, 1024
// azimuth steps per revolution). Sensor frame: x forward, y left, z up. One
// scan = one instantaneous revolution (no motion distortion).
#pragma once
#include <Eigen/Core>
#include <cstdint>

#include "core/base/config.h"
#include "core/sensor/frame.h"
#include "core/synth/geometry.h"
#include "core/synth/raycast.h"
#include "core/synth/trajectory.h"

namespace higs::synth {

struct LidarConfig {
  int beams = 32;
  int azimuth_steps = 1024;
  double min_elevation_deg = -30.0;
  double max_elevation_deg = 10.0;
  double min_range_m = 0.5;
  double max_range_m = 100.0;
  double range_noise_m = 0.02;  // Gaussian sigma along the beam
  double dropout_prob = 0.0;    // random missing returns
  uint64_t noise_seed = 0;      // mixed with the frame index

  static LidarConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

class LidarSimulator {
 public:
  LidarSimulator(SynthGeometry geometry, LidarConfig config = {},
                 RayAccel accel = RayAccel::kBvh);

  // One scan: points [N,3] float32 in the sensor frame (valid returns only,
  // ordered by azimuth then beam), instance [N] int32 (instance id or
  // BackgroundId of each point), T_world_sensor, timestamp, sensor = kLidar.
  Frame scan(const Eigen::Matrix4d& T_world_sensor, int64_t index = 0,
             double timestamp_s = 0.0) const;

  std::vector<Frame> scan(const Trajectory& trajectory) const;

  // Unit beam directions in the sensor frame: [beams*azimuth_steps, 3] float32.
  torch::Tensor beam_directions() const;

  const LidarConfig& config() const { return config_; }
  const RayCaster& caster() const { return caster_; }

 private:
  LidarConfig config_;
  RayCaster caster_;
};

}  // namespace higs::synth
