// RGB-D rendering of a synthetic indoor scene by exact ray casting, with a
// structured-light depth noise model.
//
// Noise model (all seeded per frame: same scene, pose, index, seed -> same bytes):
//  - axial noise sigma(z) = a + b (z - z0)^2 metres; the defaults are the
//    Kinect v1 fit of Nguyen, Izadi, Lovell, "Modeling Kinect Sensor Noise
//    for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012:
//    sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 (set z0 = 0 for a + b z^2);
//  - dropout at depth discontinuities (a 4-neighbour differs by more than
//    edge_threshold_m + edge_threshold_rel * z) with probability edge_dropout_prob;
//  - dropout at grazing incidence (angle to the normal > max_incidence_deg);
//  - random holes: round blobs of radius hole_min..max_radius_px;
//  - min/max range cutoff, optional quantisation to millimetres.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/base/config.h"
#include "core/sensor/frame.h"
#include "core/synth/geometry.h"
#include "core/synth/raycast.h"
#include "core/synth/trajectory.h"
#include "core/synth/types.h"

namespace higs::synth {

struct DepthNoiseConfig {
  bool enabled = true;
  double sigma_a_m = 0.0012;
  double sigma_b_per_m = 0.0019;
  double sigma_z0_m = 0.4;
  double edge_threshold_m = 0.05;
  double edge_threshold_rel = 0.02;
  double edge_dropout_prob = 0.8;
  double max_incidence_deg = 80.0;
  int holes_per_frame = 4;
  double hole_min_radius_px = 1.0;
  double hole_max_radius_px = 4.0;
  bool quantize_mm = true;

  static DepthNoiseConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

struct RgbdRenderConfig {
  int width = 320;
  int height = 240;
  double hfov_deg = 60.0;
  double min_range_m = 0.3;  // depth (z) below this is invalid
  double max_range_m = 8.0;  // depth (z) beyond this is invalid
  uint64_t noise_seed = 0;   // mixed with the frame index
  DepthNoiseConfig noise;
  // Lambertian shading: ambient + diffuse * max(0, n.l) + headlight * |n.v|.
  std::vector<double> light_dir{0.3, 0.5, 1.0};  // towards the light, world frame
  double ambient = 0.30;
  double diffuse = 0.45;
  double headlight = 0.25;
  std::vector<double> wall_rgb{0.82, 0.80, 0.74};
  std::vector<double> floor_rgb{0.55, 0.42, 0.30};
  std::vector<double> ceiling_rgb{0.93, 0.93, 0.92};

  static RgbdRenderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
  BackgroundColors background_colors() const;
};

// Pinhole camera with the given horizontal FOV, principal point at the image
// centre ((W-1)/2, (H-1)/2: pixel centres at integer coordinates), square pixels.
PinholeCamera make_pinhole(int width, int height, double hfov_deg);

class RgbdRenderer {
 public:
  RgbdRenderer(const IndoorScene& scene, RgbdRenderConfig config = {},
               RayAccel accel = RayAccel::kBvh);

  // One frame: depth [H,W] float32 (0 = invalid), rgb [H,W,3] uint8,
  // instance [H,W] int32 (object instance id >= 0, or a BackgroundId < 0;
  // ground truth, also where depth dropped out), camera, T_world_sensor,
  // timestamp, sensor = kRgbd, source "synth:<seed>:<index>".
  Frame render(const Eigen::Matrix4d& T_world_cam, int64_t index = 0,
               double timestamp_s = 0.0) const;

  // Noise-free depth as the ray caster sees it (same layout as render().depth).
  torch::Tensor render_clean_depth(const Eigen::Matrix4d& T_world_cam) const;

  // Every pose of a trajectory.
  std::vector<Frame> render(const Trajectory& trajectory) const;

  const PinholeCamera& camera() const { return camera_; }
  const RgbdRenderConfig& config() const { return config_; }
  const RayCaster& caster() const { return caster_; }

 private:
  uint64_t scene_seed_;
  RgbdRenderConfig config_;
  PinholeCamera camera_;
  RayCaster caster_;
};

// Applies the depth noise model in place to a clean depth map [H,W] float32
// with per-pixel incidence cosines [H,W] float32 (|n.v|, or undefined to skip
// the grazing-angle dropout). Seeded by `seed`; used by RgbdRenderer.
void apply_depth_noise(torch::Tensor& depth, const torch::Tensor& incidence_cos,
                       const DepthNoiseConfig& config, double min_range_m, double max_range_m,
                       uint64_t seed);

}  // namespace higs::synth
