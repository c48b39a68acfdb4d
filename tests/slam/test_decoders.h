// Decoders for mapping tests that do not depend on trained weights.
#pragma once
#include <torch/torch.h>

#include "models/sdf_decoder.h"

namespace higs::test {

// An SdfDecoder whose output is the sum of its input features:
// relu(f) - relu(-f) = f per feature, summed by the output layer. With it the
// field is a plain trilinear scalar grid (the sum over levels), which any
// mapping must be able to fit.
inline SdfDecoder sum_decoder(int input_dim = 8) {
  SdfDecoderConfig c;
  c.input_dim = input_dim;
  c.hidden_dim = 2 * input_dim;
  SdfDecoder d(c);
  torch::NoGradGuard no_grad;
  auto& l0 = d->layers()[0];
  auto& l1 = d->layers()[1];
  auto eye = torch::eye(input_dim);
  l0->weight.copy_(torch::cat({eye, -eye}, 0));
  l0->bias.zero_();
  l1->weight.copy_(torch::cat({torch::ones({1, input_dim}), -torch::ones({1, input_dim})}, 1));
  l1->bias.zero_();
  return d;
}

}  // namespace higs::test
