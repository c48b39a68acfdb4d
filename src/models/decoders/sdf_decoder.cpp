#include "models/decoders/sdf_decoder.h"

#include <cmath>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/tensor_check.h"
#include "models/io/module_file.h"

namespace higs {

SdfDecoderConfig SdfDecoderConfig::from_json(const Json& j, const std::string& path) {
  SdfDecoderConfig c;
  ConfigReader r(j, path);
  r.get("input_dim", c.input_dim);
  r.get("hidden_dim", c.hidden_dim);
  r.get("hidden_layers", c.hidden_layers);
  r.get("activation", c.activation);
  r.get("softplus_beta", c.softplus_beta);
  r.finish();
  c.validate(path);
  return c;
}

Json SdfDecoderConfig::to_json() const {
  return {{"input_dim", input_dim},   {"hidden_dim", hidden_dim},
          {"hidden_layers", hidden_layers}, {"activation", activation},
          {"softplus_beta", softplus_beta}};
}

void SdfDecoderConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(input_dim > 0, p + "input_dim", "must be > 0", input_dim);
  config_require(hidden_dim > 0, p + "hidden_dim", "must be > 0", hidden_dim);
  config_require(hidden_layers >= 0, p + "hidden_layers", "must be >= 0", hidden_layers);
  config_require(activation == "relu" || activation == "softplus", p + "activation",
                 "must be \"relu\" or \"softplus\"", activation);
  config_require(std::isfinite(softplus_beta) && softplus_beta > 0, p + "softplus_beta",
                 "must be > 0", softplus_beta);
}

SdfDecoderImpl::SdfDecoderImpl(SdfDecoderConfig config) : config_(std::move(config)) {
  config_.validate("sdf_decoder");
  int in = config_.input_dim;
  for (int i = 0; i <= config_.hidden_layers; ++i) {
    const int out = i < config_.hidden_layers ? config_.hidden_dim : 1;
    layers_.push_back(register_module("linear" + std::to_string(i), torch::nn::Linear(in, out)));
    in = out;
  }
}

bool SdfDecoderImpl::frozen() const {
  for (const torch::Tensor& p : parameters()) {
    if (p.requires_grad()) return false;
  }
  return true;
}

SdfMlpLayers SdfDecoderImpl::mlp_layers() const {
  SdfMlpLayers m;
  for (const torch::nn::Linear& lin : layers_) {
    m.weight.push_back(lin->weight);
    m.bias.push_back(lin->bias);
  }
  m.relu = config_.activation == "relu";
  m.softplus_beta = config_.softplus_beta;
  return m;
}

torch::Tensor SdfDecoderImpl::forward(const torch::Tensor& features) {
  TORCH_CHECK(features.dim() == 2 && features.size(1) == config_.input_dim,
              "SdfDecoder: features must be [N, ", config_.input_dim, "], got ",
              shape_string(features));
  const torch::Tensor& w0 = layers_.front()->weight;
  const bool same_kind = features.device().is_cpu() && w0.device().is_cpu() &&
                         features.scalar_type() == w0.scalar_type() &&
                         (features.scalar_type() == torch::kFloat32 || features.scalar_type() == torch::kFloat64);
  const bool builds_graph = torch::GradMode::is_enabled() && (features.requires_grad() || !frozen());
  if (same_kind && !builds_graph) return decode_sdf_mlp(features, mlp_layers(), false).sdf;
  torch::Tensor x = features;
  for (size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 == layers_.size()) break;
    x = config_.activation == "relu" ? torch::relu(x) : torch::softplus(x, config_.softplus_beta);
  }
  return x.squeeze(1);
}

void save_sdf_decoder(const std::string& path, SdfDecoder& decoder) {
  save_module_file(path, *decoder, "sdf_decoder", decoder->config().to_json());
}

SdfDecoder load_sdf_decoder(const std::string& path, torch::Device device) {
  SdfDecoder decoder{nullptr};
  read_module_file(path, "sdf_decoder", "decoder",
                   [&](const Json& config, torch::serialize::InputArchive& archive) {
                     decoder = SdfDecoder(SdfDecoderConfig::from_json(config, "config"));
                     decoder->load(archive);
                   });
  decoder->to(device);
  return decoder;
}

}  // namespace higs
