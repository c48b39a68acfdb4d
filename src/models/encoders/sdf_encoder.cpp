#include "models/encoders/sdf_encoder.h"

#include <cmath>

#include "core/base/tensor_check.h"
#include "models/io/module_file.h"

namespace higs {

SdfEncoderConfig SdfEncoderConfig::from_json(const Json& j, const std::string& path) {
  SdfEncoderConfig c;
  ConfigReader r(j, path);
  r.get("input_channels", c.input_channels);
  r.get("cnn_channels", c.cnn_channels);
  r.get("hidden_layers", c.hidden_layers);
  r.get("kernel_size", c.kernel_size);
  r.get("mlp_hidden", c.mlp_hidden);
  r.get("output_dim", c.output_dim);
  r.get("output_scale", c.output_scale);
  r.finish();
  c.validate(path);
  return c;
}

Json SdfEncoderConfig::to_json() const {
  return {{"input_channels", input_channels}, {"cnn_channels", cnn_channels},
          {"hidden_layers", hidden_layers},   {"kernel_size", kernel_size},
          {"mlp_hidden", mlp_hidden},         {"output_dim", output_dim},
          {"output_scale", output_scale}};
}

void SdfEncoderConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(input_channels > 0, p + "input_channels", "must be > 0", input_channels);
  config_require(cnn_channels > 0, p + "cnn_channels", "must be > 0", cnn_channels);
  config_require(hidden_layers >= 1 && hidden_layers <= 6, p + "hidden_layers",
                 "must be in [1, 6]", hidden_layers);
  config_require(kernel_size >= 1 && kernel_size % 2 == 1, p + "kernel_size",
                 "must be odd and >= 1 (the lattice keeps its size)", kernel_size);
  config_require(mlp_hidden > 0, p + "mlp_hidden", "must be > 0", mlp_hidden);
  config_require(output_dim > 0, p + "output_dim", "must be > 0", output_dim);
  config_require(std::isfinite(output_scale) && output_scale > 0, p + "output_scale",
                 "must be > 0", output_scale);
}

SdfEncoderImpl::SdfEncoderImpl(SdfEncoderConfig config) : config_(std::move(config)) {
  config_.validate("sdf_encoder");
  int in = config_.input_channels, out = config_.cnn_channels;
  for (int l = 0; l < config_.hidden_layers; ++l, in = out, out *= 2) {
    const auto opts = torch::nn::Conv3dOptions(in, out, config_.kernel_size).padding(config_.kernel_size / 2);
    convs_.push_back(register_module("conv" + std::to_string(l), torch::nn::Conv3d(opts)));
  }
  mlp_hidden_ = register_module("mlp_hidden", torch::nn::Linear(in, config_.mlp_hidden));
  mlp_out_ = register_module("mlp_out", torch::nn::Linear(config_.mlp_hidden, config_.output_dim));
}

torch::Tensor SdfEncoderImpl::forward(const torch::Tensor& pooled) {
  TORCH_CHECK(pooled.dim() == 4 && pooled.size(0) == config_.input_channels,
              "SdfEncoder: pooled must be [", config_.input_channels, ",X,Y,Z], got ", pooled.sizes());
  torch::Tensor h = pooled.unsqueeze(0);
  for (auto& conv : convs_) h = torch::relu(conv->forward(h));
  // [1,C,X,Y,Z] -> [X*Y*Z, C]: row order x*Y*Z + y*Z + z.
  h = h.squeeze(0).flatten(1).t();
  return mlp_out_->forward(torch::relu(mlp_hidden_->forward(h))) * config_.output_scale;
}

void save_sdf_encoder(const std::string& path, SdfEncoder& encoder) {
  save_module_file(path, *encoder, "sdf_encoder", encoder->config().to_json());
}

SdfEncoder load_sdf_encoder(const std::string& path, torch::Device device) {
  SdfEncoder encoder{nullptr};
  read_module_file(path, "sdf_encoder", "encoder",
                   [&](const Json& config, torch::serialize::InputArchive& archive) {
                     encoder = SdfEncoder(SdfEncoderConfig::from_json(config, "config"));
                     encoder->load(archive);
                   });
  encoder->to(device);
  return encoder;
}

std::string sdf_encoder_file_name(size_t level) { return "sdf_encoder_l" + std::to_string(level + 1) + ".pt"; }

std::vector<SdfEncoder> load_sdf_encoders(const std::string& dir, size_t levels) {
  std::vector<SdfEncoder> encoders;
  for (size_t l = 0; l < levels; ++l) encoders.push_back(load_sdf_encoder(dir + "/" + sdf_encoder_file_name(l)));
  return encoders;
}

}  // namespace higs
