// Vision-language decoder D_vl (Sec. 3.1 VL cost, App. B.1 of the paper): an
// MLP from the concatenated VL grid features (2 levels x 64 = 128) through
// hidden layers 256, 256, 512, 512 (ReLU) to a 768-d feature in the space of
// the lifted CLIP features. Its output is not normalised: the VL cost
// (slam/semantics/vl_loss.h) compares directions only. Pre-trained over many
// synthetic rooms (higs_train decoder --feature vl) and frozen in mapping.
//
// linear_skip (our change, off in the paper's form): a bias-free linear map
// from the input straight to the output, added to the MLP's output, so the
// decoder's range holds a linear image of the grid features. The lifted
// features of one object category in two colours differ by a small
// direction (the colour part, ~6 % of a simulated feature's energy); the
// plain MLP's output over held-out rooms kept about 60 % of that margin
// (README, bench_grounding_free), the skip lets the grids carry it linearly.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs {

struct VlDecoderConfig {
  int input_dim = 128;                         // sum of the VL grid's d_l
  std::vector<int> hidden_dims{256, 256, 512, 512};  // App. B.1
  int output_dim = 768;                        // CLIP ViT-L/14 width
  bool linear_skip = false;                    // + S x, S [output_dim, input_dim] (see above)

  static VlDecoderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class VlDecoderImpl : public torch::nn::Module {
 public:
  explicit VlDecoderImpl(VlDecoderConfig config = {});

  // features: [N, input_dim] float -> [N, output_dim] (unnormalised).
  torch::Tensor forward(const torch::Tensor& features);

  const VlDecoderConfig& config() const { return config_; }
  // True when no parameter requires a gradient (frozen for mapping).
  bool frozen() const;
  // The linear layers in order; ReLU follows every one but the last.
  const std::vector<torch::nn::Linear>& layers() const { return layers_; }
  // The skip map S (bias-free), or an empty holder without linear_skip.
  const torch::nn::Linear& skip() const { return skip_; }

 private:
  VlDecoderConfig config_;
  std::vector<torch::nn::Linear> layers_;
  torch::nn::Linear skip_{nullptr};
};

TORCH_MODULE(VlDecoder);

// Weight files (models/io/module_file.h, kind "vl_decoder").
void save_vl_decoder(const std::string& path, VlDecoder& decoder);
VlDecoder load_vl_decoder(const std::string& path, torch::Device device = torch::kCPU);

}  // namespace higs
