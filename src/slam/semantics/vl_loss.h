// The VL cost of the paper (Sec. 3.1): the cosine distance between the
// decoded feature h_vl(x) and the lifted feature y at surface points,
// L_vl = mean_i (1 - cos(h_vl(x_i), y_i)). Only directions count: CLIP
// features are compared by cosine similarity at query time too.
#pragma once
#include <torch/types.h>

namespace higs {

// pred, target: [M,D] float -> scalar mean cosine distance (0 for M = 0).
// Differentiable in pred; the norm is clamped at 1e-8 so a zero prediction
// has a finite gradient.
torch::Tensor cosine_feature_loss(const torch::Tensor& pred, const torch::Tensor& target);

// Row-wise cosine similarity [M] of pred and target (no autograd needed).
torch::Tensor cosine_similarity_rows(const torch::Tensor& pred, const torch::Tensor& target);

}  // namespace higs
