// Fast Point Transformer block on a sparse voxel lattice (Park et al., "Fast
// Point Transformer", CVPR 2022, Sec. 3.2-3.3; used by the vision-language
// encoder, Sec. 4.2 and App. B.2 of the HIGS paper, Eq. fpt_original_feature /
// fpt_decomp_attn).
//
// Lightweight self-attention (LSA) of one layer, for vertex i with neighbour
// j at lattice offset k(ij) = v_j - v_i:
//   g_i   = f_i + delta_abs(c_i - v_i)             centroid-aware feature
//   q_i   = W_q g_i,  u_j = W_v g_j                 query, value
//   a_ij^h = cos(q_i^h, P_k(ij)^h)                  per head h, P a learned table
//   f'_i  = W_o concat_h sum_{j in N(i)} a_ij^h u_j^h
// As in the reference implementation (POSTECH-CVLab/FastPointTransformer,
// src/models/fast_point_transformer.py, and its CUDA kernels dot_product /
// scalar_attention) the cosine weights are used as they are: no softmax and
// no division by their sum (the code comment there says "softmax
// normalization", but the kernels only take normalised dot products and sum).
// SDF-guided variant (HIGS Sec. 3.3.1, Eq. fpt_new_feature): with
// sdf_guided, each layer adds MLP_2(t_i) to g_i, t_i the estimate of the
// vector from the vertex to its surface projection that the caller computes
// from the vertex's SDF features (t_i = MLP_1(d_i), one MLP_1 per network),
// so g_i = f_i + delta_abs(c_i - v_i) + delta_sdf(d_i).
// The block is FPT's ResidualBlockWithPointsBase:
//   out = ReLU(f + BN(LSA_2(ReLU(BN(LSA_1(f))))))
// BatchNorm couples the vertices of a batch in training mode (and needs more
// than one vertex there); in eval mode each output depends on its
// neighbourhood only.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>

#include "core/base/config.h"

namespace higs {

// Neighbours of every vertex of a sparse integer lattice, through a hash map
// on packed 64-bit coordinate keys (O(N (2r+1)^3)).
// vertex_ijk: [N,3] int64 lattice coordinates, unique rows, each coordinate in
//             [-2^20 + radius, 2^20 - radius); any device (read on the CPU).
// returns:    [N, (2r+1)^3] int64 on vertex_ijk's device. Column
//             k = ((dx + r) * (2r+1) + (dy + r)) * (2r+1) + (dz + r)
//             (dx outer, dz inner, each offset from -r to r) holds the row of
//             the vertex vertex_ijk[i] + (dx,dy,dz), or -1 where there is
//             none. Column (2r+1)^3 / 2 (offset 0) is the vertex itself.
torch::Tensor hash_neighbours(const torch::Tensor& vertex_ijk, int radius = 1);

// out[i,h,:] = sum_k attn[i,k,h] * values[neighbours[i,k],h,:] over the
// offsets k with a neighbour (neighbours >= 0): the aggregation of FPT's
// lightweight self-attention. values [N,H,C], attn [N,K,H], neighbours
// [N,K] int64. Differentiable; without a gradient to record (inference, CPU)
// one raw pass does it.
torch::Tensor neighbour_sum(const torch::Tensor& values, const torch::Tensor& attn, const torch::Tensor& neighbours);

struct FptBlockConfig {
  int channels = 256;  // C, input = output width (App. B.2: 256)
  int heads = 8;       // FPT default; C must be a multiple
  int radius = 1;      // neighbourhood (2r+1)^3 (FPT kernel_size 3)
  bool sdf_guided = false;  // adds MLP_2(t_i) to g_i (HIGS Eq. fpt_new_feature)

  static FptBlockConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// One LSA layer (FPT's LightweightSelfAttentionLayer with a full [K,C]
// relative-position table, as its "Legacy" variant). Part of FptBlock.
class LightweightSelfAttentionImpl : public torch::nn::Module {
 public:
  LightweightSelfAttentionImpl(int channels, int heads, int radius, bool sdf_guided = false);

  // features: [N,C]; centroid_offset: [N,3] same dtype; neighbours: [N,K]
  // int64 (hash_neighbours); surface_offset: [N,3] t_i when sdf_guided, else
  // undefined. Shapes are checked by FptBlock. -> [N,C]
  torch::Tensor forward(const torch::Tensor& features, const torch::Tensor& centroid_offset,
                        const torch::Tensor& neighbours, const torch::Tensor& surface_offset = {});

 private:
  int channels_, heads_, kernel_volume_;
  torch::nn::Linear pos_hidden_{nullptr}, pos_out_{nullptr};  // delta_abs: 3 -> C -> C
  torch::nn::Linear sdf_hidden_{nullptr}, sdf_out_{nullptr};  // MLP_2: 3 -> C -> C (sdf_guided)
  torch::nn::Linear query_{nullptr}, value_{nullptr}, out_{nullptr};
  torch::Tensor rel_pos_;  // P [K, C], row k = neighbour offset k
};

TORCH_MODULE(LightweightSelfAttention);

class FptBlockImpl : public torch::nn::Module {
 public:
  explicit FptBlockImpl(FptBlockConfig config = {});

  // features:        [N,C] float32 or float64 (the module's dtype), one row per vertex
  // centroid_offset: [N,3] same dtype: (mean point position - vertex
  //                  position) / voxel size, in [-1,1]; 0 where unknown
  // neighbours:      [N,(2r+1)^3] int64 from hash_neighbours (rows in [-1,N),
  //                  trusted, not range-checked)
  // surface_offset:  [N,3] same dtype, t_i = MLP_1(d_i), required with
  //                  sdf_guided and refused without
  // returns:         [N,C]; N = 0 gives [0,C]. Permutation-equivariant over rows.
  torch::Tensor forward(const torch::Tensor& features, const torch::Tensor& centroid_offset,
                        const torch::Tensor& neighbours, const torch::Tensor& surface_offset = {});

  const FptBlockConfig& config() const { return config_; }

 private:
  FptBlockConfig config_;
  LightweightSelfAttention attn1_{nullptr}, attn2_{nullptr};
  torch::nn::BatchNorm1d norm1_{nullptr}, norm2_{nullptr};
};

TORCH_MODULE(FptBlock);

}  // namespace higs
