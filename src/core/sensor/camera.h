// Pinhole camera model. Pixel (u,v) has its centre at integer coordinates;
// camera frame is x right, y down, z forward (OpenCV convention).
#pragma once
#include <torch/types.h>

#include <nlohmann/json.hpp>

namespace higs {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  // Camera with a horizontal field of view in degrees, principal point at the centre.
  static PinholeCamera from_fov(int width, int height, double hfov_deg);

  // Same camera for an image scaled by `s` (e.g. 0.5 halves the resolution).
  PinholeCamera scaled(double s) const;

  nlohmann::json to_json() const;
  static PinholeCamera from_json(const nlohmann::json& j, const std::string& path);
  // Throws higs::Error when sizes or focal lengths are not positive.
  void validate(const std::string& what) const;

  // depth: [H,W] float32 metres, 0 = invalid -> points [N,3] float32 in the
  // camera frame for valid pixels; `pixels` (if given) gets [N,2] int64 (v,u).
  torch::Tensor unproject(const torch::Tensor& depth, torch::Tensor* pixels = nullptr) const;

  // Per-pixel ray directions in the camera frame with z = 1: [H,W,3] float32,
  // so that point = depth * dir.
  torch::Tensor ray_directions() const;

  // points_cam: [N,3] -> pixel coordinates [N,2] (u,v) float and depth [N].
  torch::Tensor project(const torch::Tensor& points_cam, torch::Tensor* depth = nullptr) const;
};

}  // namespace higs
