// The SDF cost of one mapping step (Eq. 2 decoder, Eq. 4-7 cost; sdf_loss.h)
// for a frozen decoder, fused into one op. The decoder kernel
// (models/decoders/sdf_decoder_kernel.h) gives h = D(f) and dh/df per point
// in one pass; one more pass gives c(h, b) and dc/df = c'(h) dh/df. Autograd
// holds one node between the grid query and the three scalar costs instead
// of a dozen ops over [M, hidden] activations (the decoder's matrix products
// with K = 8 and the elementwise cost ops were ~40 % of a mapping step). Values equal sdf_loss(decoder(f), b) up to summation
// order, derivatives included at the cost's kinks (|.|' = 0 at 0, the two
// bounds share the gradient where equal, like torch::maximum).
#pragma once
#include <torch/types.h>

#include "slam/sdf/sdf_loss.h"

namespace higs {

class SdfDecoderImpl;

// True when no decoder parameter requires a gradient (mapping freezes the
// decoder except in the "no-ed" ablation, which needs the autograd path).
bool decoder_is_frozen(const SdfDecoderImpl& decoder);

// features: [M, decoder input_dim] float32/float64 (e.g. the grid query,
// differentiable); bound: [M] ray bounds. The decoder must be frozen
// (decoder_is_frozen); its weights are read in the features' dtype.
// Returns the terms of sdf_loss, differentiable in `features` only.
SdfLossTerms fused_sdf_cost(const torch::Tensor& features, const torch::Tensor& bound,
                            const SdfDecoderImpl& decoder, const SdfLossConfig& config);

}  // namespace higs
