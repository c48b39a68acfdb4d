// SDF supervision samples along depth rays, after iSDF (Ortiz et al., RSS
// 2022), as Sec. 4.1 of the paper uses them (docs/ARCHITECTURE.md). Per frame
// `rays_per_frame` rays are drawn among the pixels (or LiDAR points) with
// valid depth; along each ray with measured depth D the samples are
//   - one at the measured surface (z = D),
//   - surface_samples - 1 at z = D + N(0, surface_sigma_m), clamped to
//     [min_depth_m, D + dist_behind_surface_m],
//   - stratified_samples stratified samples over [min_depth_m, D + dist_behind_surface_m]
//     (one uniform sample per equal-length bin).
// Each sample gets the "ray" bound b = (D - z) * |dir| (iSDF's "ray" bounds
// method): the distance to the measured surface along the ray, an upper
// bound of the SDF in front of the surface and a near-surface SDF target.
// Defaults are iSDF's (its replicaCAD config: n_rays 200, n_strat_samples 19,
// n_surf_samples 8, depth_range [0.07, 12], dist_behind_surf 0.1; surface
// offsets with standard deviation 0.1 m in its sampler).
#pragma once
#include <torch/types.h>

#include "core/base/config.h"
#include "slam/sdf/ray_bank.h"

namespace higs {

struct SdfSamplingConfig {
  int rays_per_frame = 200;
  int stratified_samples = 19;
  int surface_samples = 8;        // including the one at the measured surface
  double min_depth_m = 0.07;      // start of the stratified range (and rays shorter are dropped)
  double max_depth_m = 12.0;      // rays longer are dropped
  double dist_behind_surface_m = 0.1;
  double surface_sigma_m = 0.1;

  static SdfSamplingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
  int samples_per_ray() const { return stratified_samples + surface_samples; }
};

// What kind of sample a point is (SdfSamples::kind).
enum class SdfSampleKind : int8_t { kSurface = 0, kNearSurface = 1, kStratified = 2 };

// M = num_rays * samples_per_ray samples, ray-major: the samples of ray r are
// rows [r * samples_per_ray, (r + 1) * samples_per_ray), surface sample first,
// then the near-surface samples, then the stratified ones.
struct SdfSamples {
  torch::Tensor points;  // [M,3] float32, world frame
  torch::Tensor bound;   // [M] float32, ray bound b (metres, < 0 behind the surface)
  torch::Tensor kind;    // [M] int8, SdfSampleKind
  torch::Tensor frame;   // [M] int64, frame (bank index) of each sample
  int64_t num_rays = 0;
  int samples_per_ray = 0;
};

// Samples rays_per_frame rays of every frame in `frames` ([B] int64 bank
// indices; frames without rays are skipped): three random draws (ray choice,
// near-surface offsets, stratified jitter), then one parallel pass over the
// rays. Randomness comes from `generator` (a CPU generator; undefined =
// torch's default); for a given generator state the samples do not depend
// on the thread count.
SdfSamples sample_sdf_rays(const RayBank& bank, const torch::Tensor& frames,
                           const SdfSamplingConfig& config,
                           c10::optional<at::Generator> generator = c10::nullopt);

}  // namespace higs
