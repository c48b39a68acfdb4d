// The VL cost of one mapping step (Sec. 3.1: L_vl = mean_i 1 - cos(h_vl(x_i),
// y_i); vl_loss.h) for a frozen VL decoder, as one autograd node from the
// queried grid features to the scalar cost.
//
// The decoder ends in a linear layer h = W a + b (a: the last hidden layer,
// 512 wide; h: 768). The cost needs only h . y and |h|:
//   h . y = a . (W^T y) + b . y          (W^T y once per target-table row),
//   |h|^2 = a^T (W^T W) a + 2 (W^T b) . a + |b|^2,
// and so does its gradient in a. Per point this replaces the 512 x 768
// product of the last layer (and its transpose in the backward pass) by one
// 512 x 512 product with the Gram matrix W^T W: ~30 % fewer multiply-adds
// for the 128-256-256-512-512-768 decoder, and no [M, 768] tensors. The
// forward pass also computes the gradient in the features, so the backward
// pass is one scale. Values and gradients equal
// cosine_feature_loss(decoder(features), table[rows]) up to rounding.
// With the decoder's linear skip (h = W a + S x + b) the same algebra runs
// on the stacked layer [W S] and activation [a; x]: the gradient's last
// input_dim columns go straight to the features.
#pragma once
#include <torch/types.h>

#include "models/decoders/vl_decoder.h"

namespace higs {

class FusedVlCost {
 public:
  // decoder: frozen (no parameter requires a gradient), or the constructor
  // throws higs::Error; target_table [T, output_dim] float, one row per
  // target feature (e.g. FeatureBank::feature_table()). Weights and table
  // are read in the table's dtype. Tables of up to precompute_rows rows get
  // W^T y for every row once (per-mask tables: a few thousand rows); larger
  // ones (dense per-pixel features) get it per step for the sampled rows.
  FusedVlCost(const VlDecoderImpl& decoder, const torch::Tensor& target_table, int64_t precompute_rows = 65536);

  // features [M, input_dim] (differentiable, e.g. the VL grid query), rows
  // [M] int64 into the target table -> scalar mean cosine distance (0 for M = 0).
  torch::Tensor operator()(const torch::Tensor& features, const torch::Tensor& rows) const;

 private:
  std::vector<torch::Tensor> hidden_w_, hidden_b_;  // the layers before the last
  int64_t input_dim_ = 0;
  bool skip_ = false;          // the decoder's linear skip, stacked into w_
  torch::Tensor gram_;         // W^T W [K,K]
  torch::Tensor w_t_b_;        // W^T b [K]
  double b_norm2_ = 0;         // |b|^2
  torch::Tensor w_, b_;        // the last layer [D,K] ([W S] with the skip), [D]
  torch::Tensor table_;        // y [T,D]
  torch::Tensor table_w_;      // rows y^T W [T,K] (undefined: per step)
  torch::Tensor table_b_;      // b . y [T]
  torch::Tensor table_norm_;   // |y| [T]
};

}  // namespace higs
