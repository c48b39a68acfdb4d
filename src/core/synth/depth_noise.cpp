// Structured-light depth noise (see synth_render.h for the model and sources).
#include <ATen/Parallel.h>

#include <cmath>

#include "core/synth/random.h"
#include "core/synth/render.h"
#include "core/base/tensor_check.h"

namespace higs::synth {
namespace {


// Counter-based standard normal for pixel `i`: identical whatever the thread split.
double pixel_normal(uint64_t seed, int64_t i) {
  const uint64_t a = derive_seed(seed, static_cast<uint64_t>(2 * i));
  const uint64_t b = splitmix64(a);
  const double u1 = 1.0 - unit_double(a), u2 = unit_double(b);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double pixel_uniform(uint64_t seed, int64_t i) {
  return unit_double(derive_seed(seed, static_cast<uint64_t>(2 * i + 1)));
}

}  // namespace

void apply_depth_noise(torch::Tensor& depth, const torch::Tensor& incidence_cos,
                       const DepthNoiseConfig& cfg, double min_range_m, double max_range_m,
                       uint64_t seed) {
  check_tensor(depth, "depth", {-1, -1}, torch::kFloat32);
  TORCH_CHECK(depth.is_contiguous(), "apply_depth_noise: depth must be contiguous");
  const bool use_inc = incidence_cos.defined();
  if (use_inc) check_tensor(incidence_cos, "incidence_cos", {depth.size(0), depth.size(1)}, torch::kFloat32);
  const torch::Tensor inc_c = use_inc ? incidence_cos.contiguous() : torch::Tensor();
  const int64_t H = depth.size(0), W = depth.size(1);
  const torch::Tensor clean = depth.clone();
  const float* z0 = clean.data_ptr<float>();
  const float* inc = use_inc ? inc_c.data_ptr<float>() : nullptr;
  float* z = depth.data_ptr<float>();
  const double cos_max = std::cos(cfg.max_incidence_deg * kPi / 180.0);
  const uint64_t seed_noise = derive_seed(seed, 1), seed_drop = derive_seed(seed, 2);

  at::parallel_for(0, H, 8, [&](int64_t v0, int64_t v1) {
    for (int64_t v = v0; v < v1; ++v) {
      for (int64_t u = 0; u < W; ++u) {
        const int64_t i = v * W + u;
        const double zi = z0[i];
        if (zi <= 0) continue;
        // Depth discontinuity: a 4-neighbour differs by more than the threshold.
        const double thr = cfg.edge_threshold_m + cfg.edge_threshold_rel * zi;
        bool edge = false;
        const int64_t nb[4][2] = {{v - 1, u}, {v + 1, u}, {v, u - 1}, {v, u + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[0] >= H || q[1] < 0 || q[1] >= W) continue;
          const double zq = z0[q[0] * W + q[1]];
          if (zq > 0 && std::abs(zq - zi) > thr) edge = true;
        }
        if (edge && pixel_uniform(seed_drop, i) < cfg.edge_dropout_prob) {
          z[i] = 0;
          continue;
        }
        if (inc && inc[i] < cos_max) {  // grazing incidence: the pattern is lost
          z[i] = 0;
          continue;
        }
        // Axial noise, Nguyen et al. 2012: sigma(z) = a + b (z - z0)^2.
        const double dz = zi - cfg.sigma_z0_m;
        const double sigma = cfg.sigma_a_m + cfg.sigma_b_per_m * dz * dz;
        double zn = zi + sigma * pixel_normal(seed_noise, i);
        if (cfg.quantize_mm) zn = std::round(zn * 1000.0) / 1000.0;
        z[i] = (zn < min_range_m || zn > max_range_m) ? 0.0f : static_cast<float>(zn);
      }
    }
  });

  // Random holes: small round blobs (absorbing or specular patches).
  Rng rng(derive_seed(seed, 3));
  for (int k = 0; k < cfg.holes_per_frame; ++k) {
    const double cu = rng.uniform(0, static_cast<double>(W));
    const double cv = rng.uniform(0, static_cast<double>(H));
    const double r = rng.uniform(cfg.hole_min_radius_px, cfg.hole_max_radius_px);
    const int64_t ulo = std::max<int64_t>(0, static_cast<int64_t>(std::floor(cu - r)));
    const int64_t uhi = std::min<int64_t>(W - 1, static_cast<int64_t>(std::ceil(cu + r)));
    const int64_t vlo = std::max<int64_t>(0, static_cast<int64_t>(std::floor(cv - r)));
    const int64_t vhi = std::min<int64_t>(H - 1, static_cast<int64_t>(std::ceil(cv + r)));
    for (int64_t v = vlo; v <= vhi; ++v) {
      for (int64_t u = ulo; u <= uhi; ++u) {
        const double du = u + 0.5 - cu, dv = v + 0.5 - cv;
        if (du * du + dv * dv <= r * r) z[v * W + u] = 0;
      }
    }
  }
}

}  // namespace higs::synth
