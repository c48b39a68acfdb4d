// SDF decoder D_theta of Eq. 2 (Sec. 4.1; App. B.1 of the paper): an MLP from
// the concatenated level features (sum of d_l, 8 by default) through
// `hidden_layers` layers of width `hidden_dim` (1 x 64 by default) to one
// signed distance in metres. Pre-trained offline over many scenes and frozen
// during mapping.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>

#include "core/base/config.h"
#include "models/decoders/sdf_decoder_kernel.h"

namespace higs {

struct SdfDecoderConfig {
  int input_dim = 8;       // sum of the grid's d_l
  int hidden_dim = 64;
  int hidden_layers = 1;   // number of hidden layers (the paper uses one)
  std::string activation = "relu";  // "relu" or "softplus"
  double softplus_beta = 100.0;     // sharpness when activation = "softplus"

  static SdfDecoderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class SdfDecoderImpl : public torch::nn::Module {
 public:
  explicit SdfDecoderImpl(SdfDecoderConfig config = {});

  // features: [N, input_dim] float -> SDF [N] (metres). When nothing needs
  // a gradient (no grad mode, or neither the features nor any parameter
  // require one) on the CPU, it runs the fused kernel of
  // sdf_decoder_kernel.h instead of the layer-by-layer ops.
  torch::Tensor forward(const torch::Tensor& features);

  // True when no parameter requires a gradient (mapping freezes the decoder).
  bool frozen() const;

  // The layers for decode_sdf_mlp (sdf_decoder_kernel.h).
  SdfMlpLayers mlp_layers() const;

  const SdfDecoderConfig& config() const { return config_; }
  // The linear layers in order (hidden layers, then the output layer).
  const std::vector<torch::nn::Linear>& layers() const { return layers_; }

 private:
  SdfDecoderConfig config_;
  std::vector<torch::nn::Linear> layers_;
};

TORCH_MODULE(SdfDecoder);

// Decoder weight files: a torch archive holding the parameters plus a
// "config" string (SdfDecoderConfig JSON), so a file rebuilds its own module.
// Written atomically; loading names the file in every error.
void save_sdf_decoder(const std::string& path, SdfDecoder& decoder);
SdfDecoder load_sdf_decoder(const std::string& path, torch::Device device = torch::kCPU);

}  // namespace higs
