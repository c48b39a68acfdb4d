// Learned initialisation of an SDF grid (Sec. 4.2, Algorithm 1 lines 2-4 of
// the paper): level by level, coarse to fine, the residuals of the levels
// already initialised (finer levels at zero, Eq. 12) are computed at the
// supervision samples, pooled onto the next level's lattice and turned into
// that level's features by its encoder (models/sdf_encoder.h).
#pragma once
#include <torch/types.h>

#include <vector>

#include "core/grid/grid_spec.h"
#include "models/decoders/sdf_decoder.h"
#include "models/encoders/sdf_encoder.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs {

// Residual channels of Eq. 14-16 for predictions h [M] at samples with ray
// bounds b [M] -> [M,3]:
//   near surface (b < truncation_m): r1 = h - b,            r2 = r3 = 0
//   free space:                      r2 = max(h - b, 0),    r3 = max(b_lo - h, 0), r1 = 0
torch::Tensor sdf_residual_channels(const torch::Tensor& pred, const torch::Tensor& bound,
                                    const SdfLossConfig& loss);

// Average of per-sample channels [M,C] over the nearest vertex of level
// `level` of `spec` (points [M,3] float32, grid frame; points outside the
// bounds are dropped), plus one occupancy channel (1 where a sample was
// pooled) -> [C+1, X, Y, Z] float32.
torch::Tensor pool_to_level(const torch::Tensor& points, const torch::Tensor& channels,
                            const GridSpec& spec, int level);

// One level's features from the features of the coarser levels:
// `features` holds F_0..F_{level-1} (dense layout); levels >= level count as
// zero (Eq. 12). Returns E_level(pooled residuals) [X*Y*Z, d_level], with
// autograd to the encoder's parameters when grad mode is on.
torch::Tensor encode_sdf_level(int level, const GridSpec& spec, const std::vector<torch::Tensor>& features,
                               SdfDecoder& decoder, SdfEncoder& encoder, const SdfSamples& samples,
                               const SdfLossConfig& loss);

// Algorithm 1, lines 2-4: every level, coarse to fine, under NoGradGuard.
// encoders: one per level of spec. The CNN encoders see the whole lattice, so
// every level comes back in the dense layout [X*Y*Z, d], sparse ones too (a
// sparse level keeps the rows at its stored vertices, stored_vertex_ids in
// core/grid/grid_allocation.h). Throws higs::Error when the encoders do not
// match the levels.
std::vector<torch::Tensor> encode_sdf_levels(const GridSpec& spec, SdfDecoder& decoder,
                                             std::vector<SdfEncoder>& encoders,
                                             const SdfSamples& samples, const SdfLossConfig& loss);

// Zero features in the dense layout for every level of spec, sparse or not
// (the start of the recursion).
std::vector<torch::Tensor> zero_level_features(const GridSpec& spec);

}  // namespace higs
