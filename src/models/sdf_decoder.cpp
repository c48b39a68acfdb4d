#include "models/sdf_decoder.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/file_util.h"
#include "core/tensor_check.h"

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

torch::Tensor SdfDecoderImpl::forward(const torch::Tensor& features) {
  TORCH_CHECK(features.dim() == 2 && features.size(1) == config_.input_dim,
              "SdfDecoder: features must be [N, ", config_.input_dim, "], got ",
              shape_string(features));
  torch::Tensor x = features;
  for (size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 == layers_.size()) break;
    x = config_.activation == "relu" ? torch::relu(x) : torch::softplus(x, config_.softplus_beta);
  }
  return x.squeeze(1);
}

void save_sdf_decoder(const std::string& path, SdfDecoder& decoder) {
  torch::serialize::OutputArchive archive;
  decoder->save(archive);
  archive.write("config", c10::IValue(decoder->config().to_json().dump()));
  archive.write("kind", c10::IValue(std::string("sdf_decoder")));
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

SdfDecoder load_sdf_decoder(const std::string& path, torch::Device device) {
  const std::string where = "decoder file '" + path + "'";
  const std::string bytes = read_file(path);
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    c10::IValue kind, text;
    archive.read("kind", kind);
    if (!kind.isString() || kind.toStringRef() != "sdf_decoder") {
      throw Error(where + " does not hold an SDF decoder");
    }
    archive.read("config", text);
    SdfDecoder decoder(SdfDecoderConfig::from_json(Json::parse(text.toStringRef()), "config"));
    decoder->load(archive);
    decoder->to(device);
    return decoder;
  } catch (const c10::Error& e) {
    throw Error(where + " is truncated, corrupt or of another architecture: " +
                e.what_without_backtrace());
  } catch (const Json::exception& e) {
    throw Error(where + " has an unreadable config record: " + e.what());
  } catch (const Error& e) {
    const std::string msg = e.what();
    throw Error(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
  }
}

}  // namespace higs
