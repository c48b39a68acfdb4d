#include "slam/sdf/sdf_sampling.h"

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
  const auto frames = frames_in.index_select(0, (counts_all > 0).nonzero().squeeze(1));
  const int64_t n = c.rays_per_frame;
  const int64_t rays = frames.size(0) * n;
  out.num_rays = rays;

  // Ray choice, uniform over each frame's valid rays (with replacement).
  const auto ray_frame = frames.repeat_interleave(n);                      // [Rb]
  const auto count = bank.frame_count().index_select(0, ray_frame);        // [Rb]
  const auto offset = bank.frame_offset().index_select(0, ray_frame);      // [Rb]
  auto u = at::rand({rays}, gen, torch::TensorOptions().dtype(torch::kFloat64));
  auto pick = (u * count.to(torch::kFloat64)).to(torch::kInt64);
  pick = torch::minimum(pick, count - 1) + offset;
  const auto dir = bank.dirs().index_select(0, pick);   // [Rb,3]
  const auto D = bank.depth().index_select(0, pick);    // [Rb]
  const auto lo = static_cast<float>(c.min_depth_m);
  const auto far = (D + static_cast<float>(c.dist_behind_surface_m)).unsqueeze(1);  // [Rb,1]

  // Depths along the ray: surface, near-surface, stratified.
  std::vector<torch::Tensor> z_parts;
  if (c.surface_samples > 0) {
    z_parts.push_back(D.unsqueeze(1));
    if (c.surface_samples > 1) {
      auto z = D.unsqueeze(1) + static_cast<float>(c.surface_sigma_m) *
                                    at::randn({rays, c.surface_samples - 1}, gen, f32);
      z_parts.push_back(torch::minimum(z.clamp_min(lo), far));
    }
  }
  if (c.stratified_samples > 0) {
    const auto bins = torch::arange(c.stratified_samples, f32).unsqueeze(0);  // [1,S]
    const auto jitter = at::rand({rays, c.stratified_samples}, gen, f32);
    z_parts.push_back(lo + (far - lo) * (bins + jitter) / static_cast<float>(c.stratified_samples));
  }
  const auto z = torch::cat(z_parts, 1);  // [Rb,P]
  const int64_t P = z.size(1);

  // World points: R_world_sensor (z * dir) + t_world_sensor, batched over rays.
  const auto R = bank.R_world_sensor().index_select(0, ray_frame);  // [Rb,3,3]
  const auto t = bank.t_world_sensor().index_select(0, ray_frame);  // [Rb,3]
  const auto Rd = torch::bmm(R, dir.unsqueeze(2)).squeeze(2);       // [Rb,3] world direction
  out.points = (t.unsqueeze(1) + Rd.unsqueeze(1) * z.unsqueeze(2)).reshape({-1, 3});
  out.bound = ((D.unsqueeze(1) - z) * dir.norm(2, 1, true)).reshape({-1});

  std::vector<int64_t> kinds;
  for (int i = 0; i < c.surface_samples; ++i) {
    kinds.push_back(static_cast<int64_t>(i == 0 ? SdfSampleKind::kSurface : SdfSampleKind::kNearSurface));
  }
  for (int i = 0; i < c.stratified_samples; ++i) {
    kinds.push_back(static_cast<int64_t>(SdfSampleKind::kStratified));
  }
  out.kind = torch::tensor(kinds, torch::kInt64).to(torch::kInt8).repeat({rays});
  out.frame = ray_frame.repeat_interleave(P);
  return out;
}

}  // namespace higs
