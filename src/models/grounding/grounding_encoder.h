// Scene encoder of the grounding network (Sec. 3.3.1): the fine-level
// vertices' VL features f_i, embedded to the FPT width, through a stack of
// SDF-guided Fast Point Transformer blocks (models/encoders/fpt_block.h):
//   g_i = f_i + delta_abs(c_i - v_i) + delta_sdf(d_i),
//   delta_sdf = MLP_2(MLP_1(d_i)), MLP_1: d_i -> t_i (3-d, the estimated
//   vector to the surface projection, shared by all blocks), MLP_2 in each layer.
// Without use_sdf the blocks are plain FPT blocks (the ablation).
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/encoders/fpt_block.h"
#include "models/grounding/grounding_config.h"

namespace higs {

class GroundingEncoderImpl : public torch::nn::Module {
 public:
  explicit GroundingEncoderImpl(const GroundingNetConfig& config);

  // vl: [G, vl_dim]; centroid_offset: [G,3] (c_i - v_i) / voxel; sdf: [G,
  // sdf_dim] with use_sdf (ignored without); neighbours: [G,27] int64
  // (hash_neighbours of the vertices' lattice coordinates). -> [G, encoder_channels]
  torch::Tensor forward(const torch::Tensor& vl, const torch::Tensor& centroid_offset, const torch::Tensor& sdf,
                        const torch::Tensor& neighbours);

 private:
  bool use_sdf_;
  torch::nn::Sequential embed_{nullptr};
  torch::nn::Sequential surface_offset_{nullptr};  // MLP_1: d_i -> t_i
  std::vector<FptBlock> blocks_;
};

TORCH_MODULE(GroundingEncoder);

}  // namespace higs
