// SDF map-initialisation encoder E_phi_l of one grid level (Sec. 4.2, Eq. 13,
// App. B.2 of the paper). Input: the measurement residuals of the coarser
// levels at the supervision samples (Eq. 14-16; models/sdf_residuals.h),
// average-pooled onto the level's lattice vertices, plus one occupancy
// channel (1 where a sample was pooled, else 0) so the network can tell "no
// data" from "zero residual" (our addition; a 0/1 flag rather than a count so
// that it does not depend on how many rays were sampled). A small 3D CNN (hidden_layers
// layers, kernel 3, channels doubling after each layer, ReLU) processes the
// pooled grid, and a shared per-vertex MLP (one hidden layer of 16, ReLU)
// predicts the level's features F_l. The output is scaled by output_scale so
// that a freshly initialised encoder starts near the features mapping
// produces (|F| ~ 0.1).
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs {

struct SdfEncoderConfig {
  int input_channels = 4;   // 3 residuals (Eq. 14-16) + occupancy
  int cnn_channels = 8;     // width of the first hidden layer; doubles after every layer
  int hidden_layers = 2;    // App. B.2
  int kernel_size = 3;      // App. B.2
  int mlp_hidden = 16;      // App. B.2
  int output_dim = 4;       // d_l
  double output_scale = 0.1;

  static SdfEncoderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class SdfEncoderImpl : public torch::nn::Module {
 public:
  explicit SdfEncoderImpl(SdfEncoderConfig config = {});

  // pooled: [C, X, Y, Z] float (C = input_channels; the lattice of one level)
  // -> F_l [X*Y*Z, output_dim], row x*Y*Z + y*Z + z (the dense level layout).
  torch::Tensor forward(const torch::Tensor& pooled);

  const SdfEncoderConfig& config() const { return config_; }

 private:
  SdfEncoderConfig config_;
  std::vector<torch::nn::Conv3d> convs_;
  torch::nn::Linear mlp_hidden_{nullptr}, mlp_out_{nullptr};
};

TORCH_MODULE(SdfEncoder);

// Encoder weight files (models/module_file.h, kind "sdf_encoder").
void save_sdf_encoder(const std::string& path, SdfEncoder& encoder);
SdfEncoder load_sdf_encoder(const std::string& path, torch::Device device = torch::kCPU);

// "sdf_encoder_l<level + 1>.pt": the file name of level `level`'s encoder.
std::string sdf_encoder_file_name(size_t level);

// The initialisation encoders of a `levels`-level grid, coarse first:
// DIR/sdf_encoder_l1.pt .. DIR/sdf_encoder_l<levels>.pt.
std::vector<SdfEncoder> load_sdf_encoders(const std::string& dir, size_t levels);

}  // namespace higs
