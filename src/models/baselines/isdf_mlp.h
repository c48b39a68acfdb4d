// The iSDF-style baseline of the mapping benchmark (Ortiz et al., "iSDF:
// Real-Time Neural Signed Distance Fields for Robot Perception", RSS 2022,
// Sec. III): one MLP over the whole scene, no grid, no pre-training.
//
// Input: the world point, centred and scaled (x' = (x - centre) * scale_input),
// projected onto fixed directions and encoded with sines and cosines at
// octave frequencies 2^0 .. 2^(F-1) (NeRF-style positional encoding,
// Mildenhall et al. 2020); iSDF projects onto the 21 directions of one half
// of the icosahedron's vertices and edge midpoints rather than the 3 axes.
// The settings of iSDF's released configurations are the defaults: input
// scale 0.0594, 6 frequency bands (n_embed_funcs = 5, bands 2^0..2^5), the
// scaled input included, width 256, Softplus with beta = 100, the encoding
// concatenated again into the middle of the network, output scaled by 0.14,
// Xavier-normal weights. Four hidden layers, as the paper's baseline.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs {

struct IsdfMlpConfig {
  int num_frequencies = 6;                 // octave bands 2^0 .. 2^(F-1)
  double scale_input = 0.05937489;         // applied after centring
  std::string directions = "icosahedron";  // "icosahedron" (21) or "axes" (3)
  bool include_input = true;               // the scaled point is part of the encoding
  int hidden_dim = 256;
  int hidden_layers = 4;
  int skip_layer = 2;                      // hidden layer whose input gets the encoding again, -1 = none
  double softplus_beta = 100.0;
  double scale_output = 0.14;              // SDF = scale_output * network output

  static IsdfMlpConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// The 21 unit directions of the icosahedral encoding: one of each antipodal
// pair of the icosahedron's 12 vertices and the icosidodecahedron's 30
// vertices (the icosahedron's edge midpoints, axes included): [21,3] float32.
torch::Tensor icosahedron_directions();

class IsdfMlpImpl : public torch::nn::Module {
 public:
  // centre_m: the scene centre subtracted before scaling (e.g. the middle of
  // the observed bounds), stored as a buffer.
  explicit IsdfMlpImpl(IsdfMlpConfig config = {},
                       const Eigen::Vector3d& centre_m = Eigen::Vector3d::Zero());

  // points: [N,3] float32, world -> encoding [N, encoding_dim()]: the scaled
  // point (when included), then sin of every (direction, band) projection,
  // then the matching cos, directions outer, bands inner.
  torch::Tensor encode(const torch::Tensor& points) const;

  // points: [N,3] float32, world -> SDF [N] (metres). Differentiable in the
  // points (for gradients / Eikonal terms) and the weights.
  torch::Tensor forward(const torch::Tensor& points);

  int64_t encoding_dim() const;
  void set_centre(const Eigen::Vector3d& centre_m);
  const IsdfMlpConfig& config() const { return config_; }
  const std::vector<torch::nn::Linear>& hidden() const { return hidden_; }

 private:
  IsdfMlpConfig config_;
  torch::Tensor directions_;   // [3,D] buffer
  torch::Tensor frequencies_;  // [F] buffer
  torch::Tensor centre_;       // [3] buffer
  std::vector<torch::nn::Linear> hidden_;
  torch::nn::Linear output_{nullptr};
};

TORCH_MODULE(IsdfMlp);

}  // namespace higs
