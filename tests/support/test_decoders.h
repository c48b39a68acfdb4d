// Decoders for mapping tests that do not depend on trained weights.
#pragma once
#include <torch/types.h>

#include <string>

#include "models/decoders/sdf_decoder.h"

namespace higs::test {

// An SdfDecoder whose output is the mean of its input features:
// relu(f + 10) - relu(10 - f) = 2 f per feature for |f| < 10, averaged (and
// halved) by the output layer. The offset keeps both units active at f = 0,
// so zero-initialised features still get gradients. With it the field is a
// plain trilinear scalar grid (the mean over levels), which any mapping must
// be able to fit.
inline SdfDecoder mean_decoder(int input_dim = 8) {
  SdfDecoderConfig c;
  c.input_dim = input_dim;
  c.hidden_dim = 2 * input_dim;
  SdfDecoder d(c);
  torch::NoGradGuard no_grad;
  auto& l0 = d->layers()[0];
  auto& l1 = d->layers()[1];
  auto eye = torch::eye(input_dim);
  l0->weight.copy_(torch::cat({eye, -eye}, 0));
  l0->bias.fill_(10.0);
  l1->weight.copy_(torch::cat({torch::ones({1, input_dim}), -torch::ones({1, input_dim})}, 1) *
                   (0.5 / input_dim));
  l1->bias.zero_();
  return d;
}

// A randomly initialised SdfDecoder of the given shape (softplus beta 10) in
// `dtype`, its parameters frozen (no gradient) when `frozen`.
inline SdfDecoder random_sdf_decoder(int hidden_layers, const std::string& activation, torch::Dtype dtype,
                                     bool frozen) {
  SdfDecoderConfig c;
  c.hidden_layers = hidden_layers;
  c.activation = activation;
  c.softplus_beta = 10.0;
  SdfDecoder d(c);
  d->to(dtype);
  for (auto& p : d->parameters()) p.set_requires_grad(!frozen);
  return d;
}

}  // namespace higs::test
