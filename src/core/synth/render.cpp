#include "core/synth/render.h"

#include <ATen/Parallel.h>

#include <cmath>
#include <string>

#include "core/synth/random.h"

namespace higs::synth {
namespace {


struct Traced {
  torch::Tensor depth;      // [H,W] float32, 0 = no hit
  torch::Tensor incidence;  // [H,W] float32 |n.v|
  torch::Tensor rgb;        // [H,W,3] uint8
  torch::Tensor instance;   // [H,W] int32
};

Traced trace(const RayCaster& caster, const PinholeCamera& cam, const RgbdRenderConfig& cfg,
             const Eigen::Matrix4d& T_world_cam, bool shade) {
  const int H = cam.height, W = cam.width;
  Traced out;
  out.depth = torch::zeros({H, W}, torch::kFloat32);
  out.incidence = torch::zeros({H, W}, torch::kFloat32);
  out.instance = torch::empty({H, W}, torch::kInt32);
  if (shade) out.rgb = torch::zeros({H, W, 3}, torch::kUInt8);
  float* depth = out.depth.data_ptr<float>();
  float* inc = out.incidence.data_ptr<float>();
  int32_t* inst = out.instance.data_ptr<int32_t>();
  uint8_t* rgb = shade ? out.rgb.data_ptr<uint8_t>() : nullptr;
  const Eigen::Matrix3d R = T_world_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_world_cam.topRightCorner<3, 1>();
  Eigen::Vector3d light(cfg.light_dir[0], cfg.light_dir[1], cfg.light_dir[2]);
  light.normalize();
  const auto& objects = caster.geometry().objects;
  at::parallel_for(0, H, 4, [&](int64_t v0, int64_t v1) {
    std::vector<double> o(3 * W), d(3 * W), th(W), n(3 * W), zc(W);
    std::vector<int32_t> id(W), obj(W);
    for (int64_t v = v0; v < v1; ++v) {
      for (int u = 0; u < W; ++u) {
        // Pinhole ray through the pixel centre (OpenCV camera frame).
        Eigen::Vector3d dc((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        dc.normalize();
        zc[u] = dc.z();
        const Eigen::Vector3d dw = R * dc;
        for (int k = 0; k < 3; ++k) {
          o[3 * u + k] = t[k];
          d[3 * u + k] = dw[k];
        }
      }
      caster.cast_raw(o.data(), d.data(), W, 1e9, 1e-6, th.data(), id.data(),
                      obj.data(), n.data());
      for (int u = 0; u < W; ++u) {
        const int64_t p = v * W + u;
        inst[p] = id[u];
        if (!std::isfinite(th[u])) continue;
        depth[p] = static_cast<float>(th[u] * zc[u]);
        const double cos_view = -(n[3 * u] * d[3 * u] + n[3 * u + 1] * d[3 * u + 1] + n[3 * u + 2] * d[3 * u + 2]);
        inc[p] = static_cast<float>(std::abs(cos_view));
        if (!shade) continue;
        Eigen::Vector3d albedo = Eigen::Vector3d::Ones();
        if (obj[u] >= 0) {
          albedo = objects[obj[u]].rgb;
        } else {
          const Eigen::Vector3d c_wall(cfg.wall_rgb[0], cfg.wall_rgb[1], cfg.wall_rgb[2]);
          const Eigen::Vector3d c_floor(cfg.floor_rgb[0], cfg.floor_rgb[1], cfg.floor_rgb[2]);
          const Eigen::Vector3d c_ceil(cfg.ceiling_rgb[0], cfg.ceiling_rgb[1], cfg.ceiling_rgb[2]);
          albedo = id[u] == kFloor ? c_floor : (id[u] == kCeiling ? c_ceil : c_wall);
        }
        const double n_l = n[3 * u] * light.x() + n[3 * u + 1] * light.y() + n[3 * u + 2] * light.z();
        // Lambertian: ambient + directional light + a weak light at the camera.
        const double s = cfg.ambient + cfg.diffuse * std::max(0.0, n_l) + cfg.headlight * std::abs(cos_view);
        for (int k = 0; k < 3; ++k) {
          const double c = std::min(1.0, std::max(0.0, albedo[k] * s));
          rgb[3 * p + k] = static_cast<uint8_t>(std::lround(c * 255.0));
        }
      }
    }
  });
  return out;
}

void range_cut(torch::Tensor& depth, double min_range_m, double max_range_m) {
  float* z = depth.data_ptr<float>();
  const int64_t n = depth.numel();
  for (int64_t i = 0; i < n; ++i) {
    if (z[i] < min_range_m || z[i] > max_range_m) z[i] = 0.0f;
  }
}

}  // namespace

PinholeCamera make_pinhole(int width, int height, double hfov_deg) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_deg * kPi / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

RgbdRenderer::RgbdRenderer(const IndoorScene& scene, RgbdRenderConfig config, RayAccel accel)
    : scene_seed_(scene.seed),
      config_(std::move(config)),
      camera_(make_pinhole(config_.width, config_.height, config_.hfov_deg)),
      caster_(make_indoor_geometry(scene, config_.background_colors()), accel) {
  config_.validate("render");
}

Frame RgbdRenderer::render(const Eigen::Matrix4d& T_world_cam, int64_t index,
                           double timestamp_s) const {
  Traced tr = trace(caster_, camera_, config_, T_world_cam, true);
  range_cut(tr.depth, config_.min_range_m, config_.max_range_m);
  if (config_.noise.enabled) {
    const uint64_t seed = derive_seed(derive_seed(scene_seed_, config_.noise_seed),
                                      static_cast<uint64_t>(index));
    apply_depth_noise(tr.depth, tr.incidence, config_.noise, config_.min_range_m,
                      config_.max_range_m, seed);
  }
  Frame f;
  f.index = index;
  f.timestamp_s = timestamp_s;
  f.sensor = SensorKind::kRgbd;
  f.T_world_sensor = T_world_cam;
  f.depth = tr.depth;
  f.camera = camera_;
  f.rgb = tr.rgb;
  f.instance = tr.instance;
  f.source = "synth:" + std::to_string(scene_seed_) + ":" + std::to_string(index);
  return f;
}

torch::Tensor RgbdRenderer::render_clean_depth(const Eigen::Matrix4d& T_world_cam) const {
  Traced tr = trace(caster_, camera_, config_, T_world_cam, false);
  range_cut(tr.depth, config_.min_range_m, config_.max_range_m);
  return tr.depth;
}

std::vector<Frame> RgbdRenderer::render(const Trajectory& trajectory) const {
  std::vector<Frame> frames;
  frames.reserve(trajectory.size());
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const double ts = i < trajectory.timestamps_s.size() ? trajectory.timestamps_s[i] : 0.0;
    frames.push_back(render(trajectory.T_world_cam[i], static_cast<int64_t>(i), ts));
  }
  return frames;
}

}  // namespace higs::synth
