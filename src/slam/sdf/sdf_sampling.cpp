#include "slam/sdf/sdf_sampling.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {

SdfSamplingConfig SdfSamplingConfig::from_json(const Json& j, const std::string& path) {
  SdfSamplingConfig c;
  ConfigReader r(j, path);
  r.get("rays_per_frame", c.rays_per_frame);
  r.get("stratified_samples", c.stratified_samples);
  r.get("surface_samples", c.surface_samples);
  r.get("min_depth_m", c.min_depth_m);
  r.get("max_depth_m", c.max_depth_m);
  r.get("dist_behind_surface_m", c.dist_behind_surface_m);
  r.get("surface_sigma_m", c.surface_sigma_m);
  r.finish();
  c.validate(path);
  return c;
}

Json SdfSamplingConfig::to_json() const {
  return {{"rays_per_frame", rays_per_frame},
          {"stratified_samples", stratified_samples},
          {"surface_samples", surface_samples},
          {"min_depth_m", min_depth_m},
          {"max_depth_m", max_depth_m},
          {"dist_behind_surface_m", dist_behind_surface_m},
          {"surface_sigma_m", surface_sigma_m}};
}

void SdfSamplingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(rays_per_frame > 0, p + "rays_per_frame", "must be > 0", rays_per_frame);
  config_require(stratified_samples >= 0, p + "stratified_samples", "must be >= 0",
                 stratified_samples);
  config_require(surface_samples >= 0, p + "surface_samples", "must be >= 0", surface_samples);
  config_require(stratified_samples + surface_samples > 0, p + "surface_samples",
                 "stratified_samples + surface_samples must be > 0", surface_samples);
  config_require(std::isfinite(min_depth_m) && min_depth_m >= 0, p + "min_depth_m",
                 "must be >= 0", min_depth_m);
  config_require(std::isfinite(max_depth_m) && max_depth_m > min_depth_m, p + "max_depth_m",
                 "must be > min_depth_m", max_depth_m);
  config_require(std::isfinite(dist_behind_surface_m) && dist_behind_surface_m >= 0,
                 p + "dist_behind_surface_m", "must be >= 0", dist_behind_surface_m);
  config_require(std::isfinite(surface_sigma_m) && surface_sigma_m >= 0, p + "surface_sigma_m",
                 "must be >= 0", surface_sigma_m);
}

SdfSamples sample_sdf_rays(const RayBank& bank, const torch::Tensor& frames_in,
                           const SdfSamplingConfig& c, c10::optional<at::Generator> gen) {
  check_tensor(frames_in, "frames", {-1}, torch::kInt64);
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  SdfSamples out;
  out.samples_per_ray = c.samples_per_ray();
  // Frames without a valid ray cannot be sampled.
  const auto counts_all = bank.frame_count().index_select(0, frames_in);
  const auto frames = frames_in.index_select(0, (counts_all > 0).nonzero().squeeze(1)).contiguous();
  const int64_t n = c.rays_per_frame;
  const int64_t rays = frames.size(0) * n;
  const int S_near = c.surface_samples;
  const int S_strat = c.stratified_samples;
  const int64_t P = out.samples_per_ray;
  out.num_rays = rays;

  // The random draws, in a fixed order: ray choice u (uniform over each
  // frame's valid rays, with replacement), near-surface offsets, stratified
  // jitter. Everything after them is one pass over the rays below.
  const auto u = at::rand({rays}, gen, torch::TensorOptions().dtype(torch::kFloat64)).contiguous();
  torch::Tensor normal, jitter;
  if (S_near > 1) normal = at::randn({rays, S_near - 1}, gen, f32).contiguous();
  if (S_strat > 0) jitter = at::rand({rays, S_strat}, gen, f32).contiguous();

  out.points = torch::empty({rays * P, 3}, f32);
  out.bound = torch::empty({rays * P}, f32);
  out.kind = torch::empty({rays * P}, torch::kInt8);
  out.frame = torch::empty({rays * P}, torch::kInt64);
  if (rays == 0) return out;

  const int64_t* frame_ids = frames.data_ptr<int64_t>();
  const auto count_t = bank.frame_count().contiguous();
  const auto offset_t = bank.frame_offset().contiguous();
  const auto dirs_t = bank.dirs().contiguous();
  const auto depth_t = bank.depth().contiguous();
  const auto R_t = bank.R_world_sensor().contiguous();
  const auto t_t = bank.t_world_sensor().contiguous();
  const int64_t* count = count_t.data_ptr<int64_t>();
  const int64_t* offset = offset_t.data_ptr<int64_t>();
  const float* dirs = dirs_t.data_ptr<float>();
  const float* depth = depth_t.data_ptr<float>();
  const float* Rw = R_t.data_ptr<float>();
  const float* tw = t_t.data_ptr<float>();
  const double* u_p = u.data_ptr<double>();
  const float* normal_p = normal.defined() ? normal.data_ptr<float>() : nullptr;
  const float* jitter_p = jitter.defined() ? jitter.data_ptr<float>() : nullptr;
  float* pts = out.points.data_ptr<float>();
  float* bound = out.bound.data_ptr<float>();
  int8_t* kind = out.kind.data_ptr<int8_t>();
  int64_t* frame_out = out.frame.data_ptr<int64_t>();

  const float lo = static_cast<float>(c.min_depth_m);
  const float behind = static_cast<float>(c.dist_behind_surface_m);
  const float sigma = static_cast<float>(c.surface_sigma_m);
  const float strata = static_cast<float>(S_strat);
  at::parallel_for(0, rays, 256, [&](int64_t r0, int64_t r1) {
    for (int64_t r = r0; r < r1; ++r) {
      const int64_t f = frame_ids[r / n];
      const int64_t pick = std::min<int64_t>(static_cast<int64_t>(u_p[r] * static_cast<double>(count[f])),
                                             count[f] - 1) + offset[f];
      const float* d = dirs + 3 * pick;
      const float D = depth[pick];
      const float far = D + behind;
      const float* R = Rw + 9 * f;
      const float* t = tw + 3 * f;
      float Rd[3];
      for (int i = 0; i < 3; ++i) Rd[i] = R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2];
      // Plain float sum of squares; LibTorch's vectorised norm may fuse the
      // multiply-adds, so |dir| can differ from torch::norm in the last bit.
      const float dir_norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const int64_t base = r * P;
      for (int64_t j = 0; j < P; ++j) {
        float z;
        SdfSampleKind k;
        if (j < S_near) {
          // The surface itself, then D + N(0, sigma) clamped to [lo, far].
          z = j == 0 ? D : std::min(std::max(D + sigma * normal_p[r * (S_near - 1) + j - 1], lo), far);
          k = j == 0 ? SdfSampleKind::kSurface : SdfSampleKind::kNearSurface;
        } else {
          // One uniform sample per equal bin of [lo, far].
          const int64_t i = j - S_near;
          z = lo + (far - lo) * (static_cast<float>(i) + jitter_p[r * S_strat + i]) / strata;
          k = SdfSampleKind::kStratified;
        }
        float* p = pts + 3 * (base + j);
        for (int a = 0; a < 3; ++a) p[a] = t[a] + Rd[a] * z;
        bound[base + j] = (D - z) * dir_norm;
        kind[base + j] = static_cast<int8_t>(k);
        frame_out[base + j] = f;
      }
    }
  });
  return out;
}

}  // namespace higs
