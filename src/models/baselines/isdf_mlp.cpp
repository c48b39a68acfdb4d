#include "models/baselines/isdf_mlp.h"

#include <cmath>
#include <utility>

#include "core/base/tensor_check.h"

namespace higs {
namespace {

namespace F = torch::nn::functional;

// Keeps one of each antipodal pair: the vector whose first non-zero
// coordinate is positive.
bool canonical(const Eigen::Vector3d& v) {
  for (int a = 0; a < 3; ++a) {
    if (std::abs(v[a]) > 1e-9) return v[a] > 0;
  }
  return false;
}

// Cyclic permutations of (a, b, c) with every sign combination, normalised.
void add_cyclic(std::vector<Eigen::Vector3d>& out, double a, double b, double c) {
  const double base[3] = {a, b, c};
  for (int shift = 0; shift < 3; ++shift) {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Vector3d v;
      for (int k = 0; k < 3; ++k) {
        const double x = base[(k + shift) % 3];
        v[k] = (signs >> k) & 1 ? -x : x;
      }
      out.push_back(v.normalized());
    }
  }
}

}  // namespace

IsdfMlpConfig IsdfMlpConfig::from_json(const Json& j, const std::string& path) {
  IsdfMlpConfig c;
  ConfigReader r(j, path);
  r.get("num_frequencies", c.num_frequencies);
  r.get("scale_input", c.scale_input);
  r.get("directions", c.directions);
  r.get("include_input", c.include_input);
  r.get("hidden_dim", c.hidden_dim);
  r.get("hidden_layers", c.hidden_layers);
  r.get("skip_layer", c.skip_layer);
  r.get("softplus_beta", c.softplus_beta);
  r.get("scale_output", c.scale_output);
  r.finish();
  c.validate(path);
  return c;
}

Json IsdfMlpConfig::to_json() const {
  return Json{{"num_frequencies", num_frequencies}, {"scale_input", scale_input},
              {"directions", directions},           {"include_input", include_input},
              {"hidden_dim", hidden_dim},           {"hidden_layers", hidden_layers},
              {"skip_layer", skip_layer},           {"softplus_beta", softplus_beta},
              {"scale_output", scale_output}};
}

void IsdfMlpConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(num_frequencies >= 0 && num_frequencies <= 16, p + "num_frequencies",
                 "must be in [0, 16]", num_frequencies);
  config_require(std::isfinite(scale_input) && scale_input > 0, p + "scale_input", "must be > 0",
                 scale_input);
  config_require(directions == "icosahedron" || directions == "axes", p + "directions",
                 "must be \"icosahedron\" or \"axes\"", directions);
  config_require(include_input || num_frequencies > 0, p + "include_input",
                 "the encoding is empty without the input and without frequencies",
                 include_input);
  config_require(hidden_dim > 0, p + "hidden_dim", "must be > 0", hidden_dim);
  config_require(hidden_layers >= 1, p + "hidden_layers", "must be >= 1", hidden_layers);
  config_require(skip_layer == -1 || (skip_layer >= 1 && skip_layer < hidden_layers),
                 p + "skip_layer", "must be -1 or in [1, hidden_layers)", skip_layer);
  config_require(softplus_beta > 0, p + "softplus_beta", "must be > 0", softplus_beta);
  config_require(std::isfinite(scale_output) && scale_output > 0, p + "scale_output",
                 "must be > 0", scale_output);
}

torch::Tensor icosahedron_directions() {
  const double phi = 0.5 * (1.0 + std::sqrt(5.0));
  std::vector<Eigen::Vector3d> all;
  add_cyclic(all, 0.0, 1.0, phi);              // icosahedron vertices
  add_cyclic(all, 0.0, 0.0, 1.0);              // icosidodecahedron: the axes
  add_cyclic(all, 0.5, 0.5 * phi, 0.5 * phi * phi);  // and the other 24
  std::vector<Eigen::Vector3d> kept;
  for (const auto& v : all) {
    if (!canonical(v)) continue;
    bool seen = false;
    for (const auto& u : kept) seen = seen || (u - v).norm() < 1e-9;
    if (!seen) kept.push_back(v);
  }
  torch::Tensor out = torch::empty({static_cast<int64_t>(kept.size()), 3}, torch::kFloat32);
  auto a = out.accessor<float, 2>();
  for (size_t i = 0; i < kept.size(); ++i) {
    for (int k = 0; k < 3; ++k) a[i][k] = static_cast<float>(kept[i][k]);
  }
  return out;
}

IsdfMlpImpl::IsdfMlpImpl(IsdfMlpConfig config, const Eigen::Vector3d& centre_m)
    : config_(std::move(config)) {
  config_.validate("isdf_mlp");
  const torch::Tensor dirs =
      config_.directions == "axes" ? torch::eye(3, torch::kFloat32) : icosahedron_directions();
  directions_ = register_buffer("directions", dirs.t().contiguous());
  frequencies_ = register_buffer(
      "frequencies", torch::pow(2.0, torch::arange(config_.num_frequencies, torch::kFloat32)));
  centre_ = register_buffer("centre", torch::zeros({3}, torch::kFloat32));
  set_centre(centre_m);

  const int64_t e = encoding_dim(), hdim = config_.hidden_dim;
  for (int l = 0; l < config_.hidden_layers; ++l) {
    const int64_t in = (l == 0 ? e : hdim) + (l == config_.skip_layer ? e : 0);
    hidden_.push_back(register_module("hidden" + std::to_string(l), torch::nn::Linear(in, hdim)));
  }
  output_ = register_module("output", torch::nn::Linear(hdim, 1));
  torch::NoGradGuard no_grad;
  for (auto& layer : hidden_) torch::nn::init::xavier_normal_(layer->weight);
  torch::nn::init::xavier_normal_(output_->weight);
}

int64_t IsdfMlpImpl::encoding_dim() const {
  return (config_.include_input ? 3 : 0) + 2 * directions_.size(1) * config_.num_frequencies;
}

void IsdfMlpImpl::set_centre(const Eigen::Vector3d& c) {
  torch::NoGradGuard no_grad;
  centre_.copy_(torch::tensor({c.x(), c.y(), c.z()}, torch::kFloat32));
}

torch::Tensor IsdfMlpImpl::encode(const torch::Tensor& points) const {
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  const torch::Tensor x = (points - centre_) * static_cast<float>(config_.scale_input);
  std::vector<torch::Tensor> parts;
  if (config_.include_input) parts.push_back(x);
  if (config_.num_frequencies > 0) {
    // [N,D,1] * [F] -> [N, D*F]; cos(a) = sin(a + pi/2) as in iSDF.
    const torch::Tensor xb =
        (torch::matmul(x, directions_).unsqueeze(2) * frequencies_).flatten(1);
    parts.push_back(torch::sin(xb));
    parts.push_back(torch::cos(xb));
  }
  return torch::cat(parts, 1);
}

torch::Tensor IsdfMlpImpl::forward(const torch::Tensor& points) {
  const torch::Tensor enc = encode(points);
  const auto act = F::SoftplusFuncOptions().beta(config_.softplus_beta);
  torch::Tensor h = enc;
  for (int l = 0; l < config_.hidden_layers; ++l) {
    if (l == config_.skip_layer) h = torch::cat({h, enc}, 1);
    h = F::softplus(hidden_[l]->forward(h), act);
  }
  return output_->forward(h).squeeze(1) * config_.scale_output;
}

}  // namespace higs
