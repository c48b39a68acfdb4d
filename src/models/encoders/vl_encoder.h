// Vision-language map-initialisation encoder E^vl_phi_l of one sparse grid
// level (Sec. 4.2, Eq. 13, App. B.2 of the paper; "Visual-language
// residuals": r_j = h^vl(x_j) - y_j). Steps:
//  1. a point MLP (point_mlp_layers x [Linear, BatchNorm1d, ReLU]; the last
//     layer projects to the FPT width) embeds each point's residual;
//  2. each embedding, times the trilinear weight of each of the 8 vertices of
//     the point's cell, is splatted onto those vertices and max-pooled per
//     vertex (App. B.2). Only vertices with a row in Q_l receive anything;
//     vertices that no point reached get zeros;
//  3. per vertex, the trilinear-weighted mean position of the points that
//     reached it, minus the vertex position, over the voxel size: FPT's
//     centroid offset c_i - v_i (in [-1,1]; 0 where no point reached it);
//  4. one FPT block (models/encoders/fpt_block.h) over the allocated vertices,
//     with neighbours from hash_neighbours of their lattice coordinates;
//  5. a head MLP (C -> head_hidden -> output_dim, ReLU between), times
//     output_scale so that a fresh encoder starts near small features.
// Training mode uses BatchNorm batch statistics: it needs more than one point
// and more than one allocated vertex.
#pragma once
#include <Eigen/Core>
#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/encoders/fpt_block.h"

namespace higs {

struct VlEncoderConfig {
  int feature_dim = 768;          // D_in: the residual width (CLIP / decoder output)
  int point_mlp_layers = 6;       // App. B.2
  int point_mlp_channels = 512;   // App. B.2; the last layer outputs fpt.channels
  FptBlockConfig fpt{};           // 256 channels (App. B.2)
  int head_hidden = 256;          // App. B.2: 256 -> 256 -> 64
  int output_dim = 64;            // d_l
  double output_scale = 0.1;

  // A smaller encoder for training on a few CPU cores: 3 x 128 point MLP,
  // FPT 64 channels / 4 heads, head 64; same input and output widths.
  static VlEncoderConfig cpu();

  static VlEncoderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class VlEncoderImpl : public torch::nn::Module {
 public:
  explicit VlEncoderImpl(VlEncoderConfig config = {});

  // points:       [P,3] floating, grid (submap) frame; converted to the module's
  //               dtype. Points outside the lattice (or NaN) are ignored.
  // residual:     [P, feature_dim], the module's dtype (float32 unless moved).
  // level_index:  Q_l [X,Y,Z] int32, X,Y,Z >= 2; -1 = no row, else a row in
  //               [0, rows), each row used by exactly one vertex.
  // rows:         N_l, the number of feature rows of the level.
  // bounds_min, voxel_size_m: vertex (i,j,k) sits at bounds_min + (i,j,k) * voxel.
  // Cells follow grid_query: lower corner floor((x - min) / voxel), clamped
  // to the last cell.
  // returns:      F_l [N_l, output_dim], on the module's device.
  torch::Tensor forward(const torch::Tensor& points, const torch::Tensor& residual,
                        const torch::Tensor& level_index, int64_t rows,
                        const Eigen::Vector3d& bounds_min, double voxel_size_m);

  // The same encoder on the residual given by its parts (Sec. 3.2):
  // r_j = h_j / |h_j| - y_j / |y_j|, h [P, feature_dim] or one row shared by
  // every point; y_j = targets[j] ([P, feature_dim]) or, with target_rows
  // ([P] int64) defined, y_j = targets[target_rows[j]] of a table (one row
  // per mask). Equals forward(points, unit_residual(h, y), ...). In
  // inference (eval mode, no gradient recorded, CPU) the first layer is
  // applied to h and to the table rows separately, so neither the residual
  // nor the per-point targets are formed, BatchNorm is folded into the
  // layers, and the max-pool is one raw pass.
  torch::Tensor forward_residual(const torch::Tensor& points, const torch::Tensor& h, const torch::Tensor& targets,
                                 const torch::Tensor& target_rows, const torch::Tensor& level_index, int64_t rows,
                                 const Eigen::Vector3d& bounds_min, double voxel_size_m);
  const VlEncoderConfig& config() const { return config_; }

 private:
  bool inference_only() const;
  void check_level(const torch::Tensor& points, const torch::Tensor& level_index, int64_t rows,
                   const Eigen::Vector3d& bounds_min, double voxel_size_m) const;
  // Steps 2-5 from the point embeddings [P, fpt.channels].
  torch::Tensor encode_vertices(const torch::Tensor& points, const torch::Tensor& emb,
                                const torch::Tensor& level_index, int64_t rows, const Eigen::Vector3d& bounds_min,
                                double voxel_size_m);

  VlEncoderConfig config_;
  std::vector<torch::nn::Linear> point_linear_;
  std::vector<torch::nn::BatchNorm1d> point_norm_;
  FptBlock fpt_{nullptr};
  torch::nn::Linear head_hidden_{nullptr}, head_out_{nullptr};
};

TORCH_MODULE(VlEncoder);

// The encoder's input (Sec. 3.2, "visual-language residuals"): h / |h| - y / |y|
// row-wise, norms clamped at 1e-8; h [P,D] or one row [1,D]. Only directions
// count (the cosine cost), so external CLIP tables need not be unit.
torch::Tensor unit_residual(const torch::Tensor& h, const torch::Tensor& targets);

// Encoder weight files (models/io/module_file.h, kind "vl_encoder").
void save_vl_encoder(const std::string& path, VlEncoder& encoder);
VlEncoder load_vl_encoder(const std::string& path, torch::Device device = torch::kCPU);

}  // namespace higs
