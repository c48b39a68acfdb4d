// CPU kernel of a frozen SDF decoder (Eq. 2; sdf_decoder.h): the MLP
// f -> h evaluated point by point, without autograd and without [N, hidden]
// activations, optionally with the input gradient dh/df in the same pass
// (the decoder has one output, so dh/df is one row per point, and any cost
// c(h) gets dc/df = c'(h) dh/df without a backward through the layers).
// Used by SdfDecoderImpl::forward whenever no gradient is recorded (meshing,
// queries, encoder inputs, evaluation) and by the fused mapping cost
// (slam/sdf/fused_sdf_cost.h).
//
// The shipped decoder's shape (8 -> 64 ReLU -> 1) in float32 runs a
// fixed-size 8-lane kernel (AVX2 + FMA where the CPU has them, chosen at run
// time); other shapes and float64 run a generic loop. Values equal the
// layer-by-layer evaluation up to summation order (tests/models/decoders).
#pragma once
#include <torch/types.h>

#include <vector>

namespace higs {

struct SdfMlpLayers {
  std::vector<torch::Tensor> weight;  // [out, in] per layer, the last one [1, in]
  std::vector<torch::Tensor> bias;    // [out] per layer
  bool relu = true;                   // hidden activation: ReLU, else softplus
  double softplus_beta = 100.0;
};

struct DecodedSdf {
  torch::Tensor sdf;             // [N]
  torch::Tensor input_gradient;  // [N, input_dim] dh/df, defined when asked for
};

// features: [N, input_dim] float32/float64 on the CPU; the layers are read in
// the features' dtype.
DecodedSdf decode_sdf_mlp(const torch::Tensor& features, const SdfMlpLayers& layers,
                          bool with_input_gradient);

}  // namespace higs
