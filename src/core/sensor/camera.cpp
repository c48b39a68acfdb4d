#include "core/sensor/camera.h"

#include <cmath>

#include "core/base/config.h"
#include "core/base/tensor_check.h"

namespace higs {

PinholeCamera PinholeCamera::from_fov(int width, int height, double hfov_deg) {
  if (width <= 0 || height <= 0 || !(hfov_deg > 0 && hfov_deg < 180)) {
    throw Error("PinholeCamera::from_fov: need positive size and 0 < hfov < 180 degrees, got " +
                std::to_string(width) + "x" + std::to_string(height) + ", " +
                std::to_string(hfov_deg));
  }
  PinholeCamera c;
  c.width = width;
  c.height = height;
  // The image spans [-0.5, W - 0.5] in pixel units around integer centres.
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

PinholeCamera PinholeCamera::scaled(double s) const {
  if (!(s > 0)) throw Error("PinholeCamera::scaled: scale must be positive, got " + std::to_string(s));
  PinholeCamera c;
  c.width = std::max(1, static_cast<int>(std::lround(width * s)));
  c.height = std::max(1, static_cast<int>(std::lround(height * s)));
  // Per-axis ratios of the rounded sizes, as an image resize applies them;
  // with pixel centres at integers a coordinate maps as (x + 0.5) * r - 0.5.
  const double rx = static_cast<double>(c.width) / width;
  const double ry = static_cast<double>(c.height) / height;
  c.fx = fx * rx;
  c.fy = fy * ry;
  c.cx = (cx + 0.5) * rx - 0.5;
  c.cy = (cy + 0.5) * ry - 0.5;
  return c;
}

nlohmann::json PinholeCamera::to_json() const {
  return {{"width", width}, {"height", height}, {"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}};
}

PinholeCamera PinholeCamera::from_json(const nlohmann::json& j, const std::string& path) {
  PinholeCamera c;
  ConfigReader r(j, path);
  r.get("width", c.width);
  r.get("height", c.height);
  r.get("fx", c.fx);
  r.get("fy", c.fy);
  r.get("cx", c.cx);
  r.get("cy", c.cy);
  r.finish();
  c.validate(path);
  return c;
}

void PinholeCamera::validate(const std::string& what) const {
  const std::string p = what.empty() ? std::string("camera") : what;
  auto key = [&](const char* k) { return p + "." + k; };
  config_require(width > 0, key("width"), "must be positive", width);
  config_require(height > 0, key("height"), "must be positive", height);
  config_require(std::isfinite(fx) && fx > 0, key("fx"), "must be positive", fx);
  config_require(std::isfinite(fy) && fy > 0, key("fy"), "must be positive", fy);
  config_require(std::isfinite(cx), key("cx"), "must be finite", cx);
  config_require(std::isfinite(cy), key("cy"), "must be finite", cy);
}

torch::Tensor PinholeCamera::unproject(const torch::Tensor& depth, torch::Tensor* pixels) const {
  check_tensor(depth, "depth", {height, width}, torch::kFloat32);
  // NaN compares false, so non-finite depths count as invalid too.
  const torch::Tensor valid = (depth > 0) & torch::isfinite(depth);
  const torch::Tensor vu = torch::nonzero(valid);  // [N,2] (v,u), row-major order
  const torch::Tensor d = depth.index({valid});    // same order as nonzero
  const torch::Tensor uv = vu.to(torch::kFloat32);
  const torch::Tensor x = (uv.select(1, 1) - cx) * (d / fx);
  const torch::Tensor y = (uv.select(1, 0) - cy) * (d / fy);
  if (pixels) *pixels = vu;
  return torch::stack({x, y, d}, 1);
}

torch::Tensor PinholeCamera::ray_directions() const {
  validate("camera");
  const auto opt = torch::TensorOptions().dtype(torch::kFloat32);
  const torch::Tensor x = (torch::arange(width, opt) - cx) / fx;   // [W]
  const torch::Tensor y = (torch::arange(height, opt) - cy) / fy;  // [H]
  return torch::stack({x.view({1, width}).expand({height, width}),
                       y.view({height, 1}).expand({height, width}),
                       torch::ones({height, width}, opt)},
                      2);
}

torch::Tensor PinholeCamera::project(const torch::Tensor& points_cam, torch::Tensor* depth) const {
  check_tensor(points_cam, "points_cam", {-1, 3});
  TORCH_CHECK(points_cam.is_floating_point(), "points_cam: expected floating point, got ",
              points_cam.scalar_type());
  // No clipping: points with z <= 0 give meaningless (or infinite) pixels and
  // the caller masks them with depth > 0.
  const torch::Tensor z = points_cam.select(1, 2);
  const torch::Tensor u = points_cam.select(1, 0) / z * fx + cx;
  const torch::Tensor v = points_cam.select(1, 1) / z * fy + cy;
  if (depth) *depth = z;
  return torch::stack({u, v}, 1);
}

}  // namespace higs
