#include "models/grounding/grounding_encoder.h"

#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/normalization.h>

#include "core/base/tensor_check.h"

namespace higs {

GroundingEncoderImpl::GroundingEncoderImpl(const GroundingNetConfig& config) : use_sdf_(config.use_sdf) {
  config.validate("grounding");
  const int c = config.encoder_channels;
  embed_ = register_module("embed", torch::nn::Sequential(torch::nn::Linear(config.vl_dim, c),
                                                          torch::nn::LayerNorm(torch::nn::LayerNormOptions({c})),
                                                          torch::nn::ReLU(), torch::nn::Linear(c, c)));
  if (use_sdf_) {
    surface_offset_ = register_module(
        "surface_offset", torch::nn::Sequential(torch::nn::Linear(config.sdf_dim, c), torch::nn::ReLU(),
                                                torch::nn::Linear(c, 3)));
  }
  FptBlockConfig block;
  block.channels = c;
  block.heads = config.encoder_heads;
  block.sdf_guided = use_sdf_;
  for (int b = 0; b < config.encoder_blocks; ++b) {
    blocks_.push_back(register_module("block" + std::to_string(b), FptBlock(block)));
  }
}

torch::Tensor GroundingEncoderImpl::forward(const torch::Tensor& vl, const torch::Tensor& centroid_offset,
                                            const torch::Tensor& sdf, const torch::Tensor& neighbours) {
  const int64_t g = vl.size(0);
  check_tensor(centroid_offset, "GroundingEncoder: centroid_offset", {g, 3}, vl.scalar_type());
  torch::Tensor surface;
  if (use_sdf_) {
    TORCH_CHECK(sdf.defined() && sdf.dim() == 2 && sdf.size(0) == g, "GroundingEncoder: sdf must be [", g,
                ", sdf_dim], got ", sdf.defined() ? sdf.sizes() : at::IntArrayRef{});
    surface = surface_offset_->forward(sdf);
  }
  torch::Tensor x = embed_->forward(vl);
  for (auto& block : blocks_) x = block->forward(x, centroid_offset, neighbours, surface);
  return x;
}

}  // namespace higs
