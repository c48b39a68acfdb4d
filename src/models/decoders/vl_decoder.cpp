#include "models/decoders/vl_decoder.h"

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "models/io/module_file.h"

namespace higs {

VlDecoderConfig VlDecoderConfig::from_json(const Json& j, const std::string& path) {
  VlDecoderConfig c;
  ConfigReader r(j, path);
  r.get("input_dim", c.input_dim);
  r.get("hidden_dims", c.hidden_dims);
  r.get("output_dim", c.output_dim);
  r.get("linear_skip", c.linear_skip);
  r.finish();
  c.validate(path);
  return c;
}

Json VlDecoderConfig::to_json() const {
  return {{"input_dim", input_dim},
          {"hidden_dims", hidden_dims},
          {"output_dim", output_dim},
          {"linear_skip", linear_skip}};
}

void VlDecoderConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(input_dim > 0, p + "input_dim", "must be > 0", input_dim);
  config_require(output_dim > 0, p + "output_dim", "must be > 0", output_dim);
  for (size_t i = 0; i < hidden_dims.size(); ++i) {
    config_require(hidden_dims[i] > 0, p + "hidden_dims[" + std::to_string(i) + "]", "must be > 0",
                   hidden_dims[i]);
  }
}

VlDecoderImpl::VlDecoderImpl(VlDecoderConfig config) : config_(std::move(config)) {
  config_.validate("vl_decoder");
  int in = config_.input_dim;
  for (size_t i = 0; i <= config_.hidden_dims.size(); ++i) {
    const int out = i < config_.hidden_dims.size() ? config_.hidden_dims[i] : config_.output_dim;
    layers_.push_back(register_module("linear" + std::to_string(i), torch::nn::Linear(in, out)));
    in = out;
  }
  if (config_.linear_skip) {
    skip_ = register_module(
        "skip", torch::nn::Linear(torch::nn::LinearOptions(config_.input_dim, config_.output_dim).bias(false)));
  }
}

bool VlDecoderImpl::frozen() const {
  for (const torch::Tensor& p : parameters()) {
    if (p.requires_grad()) return false;
  }
  return true;
}

torch::Tensor VlDecoderImpl::forward(const torch::Tensor& features) {
  TORCH_CHECK(features.dim() == 2 && features.size(1) == config_.input_dim,
              "VlDecoder: features must be [N, ", config_.input_dim, "], got ", shape_string(features));
  torch::Tensor x = features;
  for (size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 < layers_.size()) x = torch::relu(x);
  }
  return skip_ ? x + skip_->forward(features) : x;
}

void save_vl_decoder(const std::string& path, VlDecoder& decoder) {
  save_module_file(path, *decoder, "vl_decoder", decoder->config().to_json());
}

VlDecoder load_vl_decoder(const std::string& path, torch::Device device) {
  VlDecoder decoder{nullptr};
  read_module_file(path, "vl_decoder", "VL decoder",
                   [&](const Json& config, torch::serialize::InputArchive& archive) {
                     decoder = VlDecoder(VlDecoderConfig::from_json(config, "config"));
                     decoder->load(archive);
                   });
  decoder->to(device);
  return decoder;
}

}  // namespace higs
