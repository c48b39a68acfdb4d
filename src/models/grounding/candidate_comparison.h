// Where each candidate of the grounding decoder stands among the others.
// Relation words compare candidates ("the chair closest to the table" is
// the chair whose distance to the table is the smallest among the chairs),
// so each selected query gets, for every per-candidate quantity q_m, its
// gaps to the mean, the soft minimum and the soft maximum of q over the
// candidates, each candidate weighted by how much it looks like the target
// (a softmax over the queries of similarity channel 0 at its vertex).
// Quantities per similarity channel k: the mean distance to the channel's
// mass and the distance to its centre; per pair of channels, the distance
// to the midpoint of their centres ("between").
#pragma once
#include <torch/types.h>

namespace higs {

// Soft extremes over the candidates: softmin = -tau log sum_m a_m exp(-q_m / tau)
// (and softmax with +), tau in the scene frame's units (the scene's largest
// half extent is 1: 0.05 is ~15 cm in a 6 m room).
constexpr double kCandidateTemperature = 0.05;

// Feature width for K channels: 3 * (2K + K(K-1)/2) gaps + 1 (the
// candidate's look relative to the best-looking one).
int64_t comparison_width(int64_t channels);

// look [B,M]: channel 0 at each query's vertex (-inf-like, e.g. -1e4, for
// learned fill-up queries that have none); offset [B,M,K,3] from each
// query's vertex to each channel's centre; distance [B,M,K] mean distance to
// each channel's mass. Returns [B,M,comparison_width(K)]: gaps
// (q - mean, q - softmin, softmax - q) scaled by 5 (O(1) for O(0.2) gaps),
// then (look - max look) / 10, clamped at -2.
torch::Tensor candidate_comparison(const torch::Tensor& look, const torch::Tensor& offset,
                                   const torch::Tensor& distance);

}  // namespace higs
