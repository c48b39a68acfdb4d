// Decoder of the grounding network, following Locate-3D's structure (McVay
// et al. 2025; Sec. 3.3.1 and App. B.3 of the HIGS paper). M learned queries;
// every layer runs
//   1. self-attention over [queries; text tokens] (padding masked),
//   2. cross-attention queries -> points,
//   3. cross-attention points -> queries (updates the point features),
//   4. a feed-forward block on the queries,
// each with a residual and a post-LayerNorm (no dropout). The points'
// positional encoding is pe_i = MLP(c_i) + MLP(d_i) (paper Eq. after
// fpt_new_feature; MLP(c_i) alone without SDF features). Heads, shared by the
// layers and applied after every one (deep supervision):
//   token alignment: cos(Wq q_m, Wt t_l) / temperature + b -> [B,M,L],
//   mask: MLP(q_m) . p_g -> [B,M,G] per-vertex logits,
//   box: centre = the mask-weighted (softmax over the vertices) mean vertex
//        position + an offset MLP(q_m), size = softplus(MLP(q_m)), in the
//        scene's normalised frame, returned in metres (xyzxyz). Locate-3D
//        regresses the box from the query alone; anchoring it on the mask
//        is our change (see the README's grounding results).
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/normalization.h>
#include <torch/nn/pimpl.h>

#include <vector>

#include "models/grounding/grounding_config.h"
#include "models/grounding/grounding_loss.h"

namespace higs {

class GroundingDecoderLayerImpl : public torch::nn::Module {
 public:
  explicit GroundingDecoderLayerImpl(const GroundingNetConfig& config);

  // queries [M,B,W], query_pos [M,1,W], text [L,B,W], text_padding [B,L] bool
  // (true = padding), points [G,B,W], point_pos [G,1,W]. Updates the three
  // sequences in place of the arguments.
  void forward(torch::Tensor& queries, const torch::Tensor& query_pos, torch::Tensor& text,
               const torch::Tensor& text_padding, torch::Tensor& points, const torch::Tensor& point_pos);

 private:
  torch::nn::MultiheadAttention self_attn_{nullptr}, query_to_points_{nullptr}, points_to_query_{nullptr};
  torch::nn::Sequential ffn_{nullptr};
  torch::nn::LayerNorm norm_self_{nullptr}, norm_query_{nullptr}, norm_points_{nullptr}, norm_ffn_{nullptr};
};

TORCH_MODULE(GroundingDecoderLayer);

// The scene's normalised frame: x_norm = (x - centre) / scale.
struct SceneFrame {
  torch::Tensor centre;  // [3]
  double scale = 1.0;
};

class GroundingDecoderImpl : public torch::nn::Module {
 public:
  explicit GroundingDecoderImpl(const GroundingNetConfig& config);

  // points: [G, encoder_channels] encoder output; coords_norm: [G,3] vertex
  // positions in the scene frame; sdf: [G, sdf_dim] with use_sdf (ignored
  // without); text: [L,B,text_width]; text_padding: [B,L] bool.
  // returns one GroundingPrediction per layer (boxes in metres).
  std::vector<GroundingPrediction> forward(const torch::Tensor& points, const torch::Tensor& coords_norm,
                                           const torch::Tensor& sdf, const torch::Tensor& text,
                                           const torch::Tensor& text_padding, const SceneFrame& frame);

 private:
  GroundingPrediction heads(const torch::Tensor& queries, const torch::Tensor& text, const torch::Tensor& points,
                            const torch::Tensor& coords_norm, const SceneFrame& frame);

  bool use_sdf_;
  double temperature_;
  torch::Tensor query_embed_, query_pos_;  // [M,W] each
  torch::nn::Linear point_in_{nullptr}, text_in_{nullptr};
  torch::nn::Sequential pos_coords_{nullptr}, pos_sdf_{nullptr};
  std::vector<GroundingDecoderLayer> layers_;
  torch::nn::Linear align_query_{nullptr}, align_text_{nullptr};
  torch::Tensor align_bias_;  // [1] learned offset of the token logits
  torch::nn::Sequential box_head_{nullptr}, mask_embed_{nullptr};
};

TORCH_MODULE(GroundingDecoder);

}  // namespace higs
