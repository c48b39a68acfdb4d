#include "slam/mapping/sdf_encoder_init.h"

#include "core/base/error.h"
#include "core/grid/grid_query.h"
#include "core/base/tensor_check.h"

namespace higs {

torch::Tensor sdf_residual_channels(const torch::Tensor& pred, const torch::Tensor& bound,
                                    const SdfLossConfig& loss) {
  check_tensor(pred, "pred", {-1});
  check_tensor(bound, "bound", {pred.size(0)});
  const auto near = bound < loss.truncation_m;
  const auto zero = torch::zeros_like(pred);
  const auto r1 = torch::where(near, pred - bound, zero);                          // Eq. 14
  const auto r2 = torch::where(near, zero, torch::relu(pred - bound));             // Eq. 15
  const auto r3 = torch::where(near, zero, torch::relu(loss.lower_bound_m - pred));  // Eq. 16
  return torch::stack({r1, r2, r3}, 1);
}

torch::Tensor pool_to_level(const torch::Tensor& points, const torch::Tensor& channels,
                            const GridSpec& spec, int level) {
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  check_tensor(channels, "channels", {points.size(0), -1});
  const auto r = spec.resolution(level);
  const double v = spec.levels[level].voxel_size_m;
  const auto origin = torch::tensor({float(spec.bounds_min.x()), float(spec.bounds_min.y()),
                                     float(spec.bounds_min.z())});
  const auto ijk = torch::round((points.detach() - origin) / float(v)).to(torch::kInt64);
  const auto hi = torch::tensor({r[0] - 1, r[1] - 1, r[2] - 1}, torch::kInt64);
  const auto inside = (ijk >= 0).all(1).logical_and((ijk <= hi).all(1)).nonzero().squeeze(1);
  const auto c = ijk.index_select(0, inside);
  const auto row = c.select(1, 0) * (r[1] * r[2]) + c.select(1, 1) * r[2] + c.select(1, 2);
  const int64_t n = r[0] * r[1] * r[2], C = channels.size(1);
  const auto x = channels.to(torch::kFloat32).index_select(0, inside);
  auto sum = torch::zeros({n, C}, x.options()).index_add(0, row, x);
  auto count = torch::zeros({n}, x.options()).index_add(0, row, torch::ones({row.size(0)}, x.options()));
  const auto mean = sum / count.clamp_min(1).unsqueeze(1);
  const auto occupied = (count > 0).to(torch::kFloat32).unsqueeze(1);
  return torch::cat({mean, occupied}, 1).t().reshape({C + 1, r[0], r[1], r[2]});
}

std::vector<torch::Tensor> zero_level_features(const GridSpec& spec) {
  std::vector<torch::Tensor> f;
  for (int l = 0; l < spec.num_levels(); ++l) {
    f.push_back(torch::zeros({spec.num_vertices(l), spec.levels[l].feature_dim}, torch::kFloat32));
  }
  return f;
}

torch::Tensor encode_sdf_level(int level, const GridSpec& spec, const std::vector<torch::Tensor>& features,
                               SdfDecoder& decoder, SdfEncoder& encoder, const SdfSamples& samples,
                               const SdfLossConfig& loss) {
  if (level < 0 || level >= spec.num_levels()) throw Error("SDF encoder: no level " + std::to_string(level));
  if (encoder->config().output_dim != spec.levels[level].feature_dim) {
    throw Error("SDF encoder of level " + std::to_string(level) + " predicts " +
                std::to_string(encoder->config().output_dim) + " features, the level has " +
                std::to_string(spec.levels[level].feature_dim));
  }
  if (encoder->config().input_channels != 4) {
    throw Error("SDF encoder of level " + std::to_string(level) + " takes " +
                std::to_string(encoder->config().input_channels) +
                " input channels; the pooled input has 4 (3 residuals + occupancy)");
  }
  // h(x; F_{0:l-1}, 0_{l:L}) at the samples (Eq. 12), then the residual channels.
  std::vector<torch::Tensor> f = zero_level_features(spec);
  for (int l = 0; l < level && l < int(features.size()); ++l) f[l] = features[l];
  // The features are in the dense layout, so the query reads every level as dense.
  GridSpec dense = spec;
  for (auto& l : dense.levels) l.sparse = false;
  const std::vector<torch::Tensor> no_index(spec.num_levels());
  torch::Tensor pooled;
  {
    torch::NoGradGuard no_grad;  // the residuals are inputs, not a path for gradients
    const auto pred = decoder->forward(grid_query(samples.points, dense, f, no_index));
    pooled = pool_to_level(samples.points, sdf_residual_channels(pred, samples.bound, loss), spec, level);
  }
  return encoder->forward(pooled);
}

std::vector<torch::Tensor> encode_sdf_levels(const GridSpec& spec, SdfDecoder& decoder,
                                             std::vector<SdfEncoder>& encoders,
                                             const SdfSamples& samples, const SdfLossConfig& loss) {
  if (int(encoders.size()) != spec.num_levels()) {
    throw Error("SDF encoder: " + std::to_string(encoders.size()) + " encoders for " +
                std::to_string(spec.num_levels()) + " grid levels");
  }
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> f = zero_level_features(spec);
  for (int l = 0; l < spec.num_levels(); ++l) {
    f[l] = encode_sdf_level(l, spec, f, decoder, encoders[l], samples, loss);
  }
  return f;
}

}  // namespace higs
