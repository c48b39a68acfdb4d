// Decoder of the grounding network, following Locate-3D's structure (McVay
// et al. 2025; Sec. 3.3.1 and App. B.3 of the HIGS paper). M learned queries;
// every layer runs
//   1. self-attention over [queries; text tokens] (padding masked),
//   2. cross-attention queries -> points,
//   3. cross-attention points -> queries (updates the point features),
//   4. a feed-forward block on the queries,
// each with a residual and a post-LayerNorm (no dropout). With
// query_selection (our change, grounding_config.h) the points first attend
// to the text tokens, a linear head scores every vertex's relevance
// (selection logits, trained on the target's vertex mask), and the M queries
// start at the M most relevant vertices (content = their features + a
// learned embedding per rank, position = their positional encoding);
// without, M learned queries and positions (Locate-3D). The points'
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

// [B,k] int64, k = min(m, G): per row of scores [B,G], greedily the best
// vertices at least `spacing` apart (coords [G,3], same units) among the
// max(64 m, 1024) best; when fewer of those are that far apart, the best
// remaining ones fill up. Non-maximum
// suppression on the relevance, so that selected queries start on different
// objects instead of all on the best one.
torch::Tensor select_spaced_vertices(const torch::Tensor& scores, const torch::Tensor& coords, int64_t m,
                                     double spacing);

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
  // without); text: [L,B,text_width]; text_padding: [B,L] bool. With
  // similarity_channels: vertex_features [G,D] (f_i) and word_vectors
  // [B,L,D] (the tokens' frozen word vectors), else undefined.
  // returns one GroundingPrediction per layer (boxes in metres).
  // target_words [B,L] 0/1: the words the rule target_word_positions takes
  // for the target (channel 0 of the similarity averages over them).
  std::vector<GroundingPrediction> forward(const torch::Tensor& points, const torch::Tensor& coords_norm,
                                           const torch::Tensor& sdf, const torch::Tensor& text,
                                           const torch::Tensor& text_padding, const SceneFrame& frame,
                                           const torch::Tensor& vertex_features = {},
                                           const torch::Tensor& word_vectors = {},
                                           const torch::Tensor& target_words = {});

 private:
  // similarity: [B,G,K] channels r_gk or undefined; reference_d2: [B,M,G]
  // squared distances (scene frame) from the selected queries' vertices to
  // every vertex, with reference_valid [M] (false for learned fill-up
  // rows), or undefined.
  GroundingPrediction heads(const torch::Tensor& queries, const torch::Tensor& text, const torch::Tensor& points,
                            const torch::Tensor& coords_norm, const SceneFrame& frame,
                            const torch::Tensor& similarity, const torch::Tensor& reference_d2,
                            const torch::Tensor& reference_valid);

  // [M,B,W]: MLP of each selected query's relation to the K channels' mass
  // (similarity and query selection): per channel the offset from the
  // query's vertex to the softmax_g(r_gk)-weighted mean vertex and the
  // weighted mean distance, i.e. where the things named by channel k lie
  // relative to this candidate (closest / farthest, on / under, left /
  // right, between are functions of these).
  // With relation_comparison, also candidate_comparison's features.
  torch::Tensor relation_features(const torch::Tensor& similarity, const torch::Tensor& coords_norm,
                                  const torch::Tensor& reference, const torch::Tensor& reference_d2,
                                  const torch::Tensor& picked);

  // Queries [M,B,W] and their positions [M,B or 1,W]; with query_selection
  // from the best vertices of `selection` [B,G] at least `spacing` apart in
  // coords_norm (learned rows fill up when G < M); `picked` gets [k,B] int64.
  std::pair<torch::Tensor, torch::Tensor> initial_queries(const torch::Tensor& points, const torch::Tensor& point_pos,
                                                          const torch::Tensor& selection,
                                                          const torch::Tensor& coords_norm, double spacing,
                                                          int64_t batch, torch::Tensor* picked);

  bool use_sdf_, query_selection_;
  double temperature_;
  torch::Tensor query_embed_, query_pos_;  // [M,W] each
  torch::nn::Linear point_in_{nullptr}, text_in_{nullptr};
  torch::nn::Sequential pos_coords_{nullptr}, pos_sdf_{nullptr};
  std::vector<GroundingDecoderLayer> layers_;
  // [B,G,K]: the K similarity channels r_gk (similarity_channels).
  // Channel 0 averages over target_words, channels 1..K-1 over a learned
  // softmax of the tokens.
  torch::Tensor similarity_channels(const torch::Tensor& vertex_features, const torch::Tensor& word_vectors,
                                    const torch::Tensor& text, const torch::Tensor& text_padding,
                                    const torch::Tensor& target_words);

  int similarity_channels_;
  torch::nn::Linear token_weights_{nullptr};       // W -> K-1 token scores (channels 1..K-1)
  torch::nn::Sequential similarity_mlp_{nullptr};  // K -> W -> W, added to the point features
  // The channels also enter the selection and mask logits directly (a
  // linear term each), so the simplest answer, "the vertices that look like
  // the target's words", is one weight away from the start.
  torch::nn::Linear similarity_selection_{nullptr};  // K -> 1
  torch::nn::Linear similarity_mask_{nullptr};       // W -> K per query
  // Width in metres of the Gaussian prior -|c_g - ref_m|^2 / (2 sigma^2)
  // that a selected query's mask logits get around its vertex (softplus of
  // the parameter; starts at 0.4 m, object-sized).
  torch::Tensor mask_sigma_;
  torch::nn::Sequential relation_mlp_{nullptr};  // 4K (+ comparison_width(K)) -> W -> W
  bool relation_comparison_ = false;
  double min_query_spacing_m_ = 0.3;  // selected vertices at least this far apart
  torch::nn::MultiheadAttention points_to_text_{nullptr};  // query_selection only
  torch::nn::LayerNorm norm_text_fusion_{nullptr};
  torch::nn::Linear selection_head_{nullptr};
  torch::nn::Linear align_query_{nullptr}, align_text_{nullptr};
  torch::Tensor align_bias_;  // [1] learned offset of the token logits
  torch::nn::Sequential box_head_{nullptr}, mask_embed_{nullptr};
};

TORCH_MODULE(GroundingDecoder);

}  // namespace higs
