#include "models/grounding/grounding_decoder.h"

#include <torch/nn/functional/normalization.h>

#include "models/grounding/box_ops.h"

namespace higs {
namespace {

torch::nn::Sequential decoder_mlp(int in, int hidden, int out) {
  return torch::nn::Sequential(torch::nn::Linear(in, hidden), torch::nn::ReLU(), torch::nn::Linear(hidden, out));
}

torch::nn::LayerNorm decoder_norm(int width) { return torch::nn::LayerNorm(torch::nn::LayerNormOptions({width})); }

torch::Tensor decoder_attend(torch::nn::MultiheadAttention& attn, const torch::Tensor& q, const torch::Tensor& k,
                     const torch::Tensor& v, const torch::Tensor& key_padding = {}) {
  return std::get<0>(attn->forward(q, k, v, key_padding, /*need_weights=*/false));
}

}  // namespace

GroundingDecoderLayerImpl::GroundingDecoderLayerImpl(const GroundingNetConfig& config) {
  const int w = config.decoder_width, h = config.decoder_heads;
  const auto options = torch::nn::MultiheadAttentionOptions(w, h).dropout(0.0);
  self_attn_ = register_module("self_attn", torch::nn::MultiheadAttention(options));
  query_to_points_ = register_module("query_to_points", torch::nn::MultiheadAttention(options));
  points_to_query_ = register_module("points_to_query", torch::nn::MultiheadAttention(options));
  ffn_ = register_module("ffn", decoder_mlp(w, config.ffn_multiplier * w, w));
  norm_self_ = register_module("norm_self", decoder_norm(w));
  norm_query_ = register_module("norm_query", decoder_norm(w));
  norm_points_ = register_module("norm_points", decoder_norm(w));
  norm_ffn_ = register_module("norm_ffn", decoder_norm(w));
}

void GroundingDecoderLayerImpl::forward(torch::Tensor& queries, const torch::Tensor& query_pos, torch::Tensor& text,
                                        const torch::Tensor& text_padding, torch::Tensor& points,
                                        const torch::Tensor& point_pos) {
  const int64_t m = queries.size(0), b = queries.size(1);
  // 1. Self-attention over [queries; text]; positions on the queries only
  // (the text tokens carry theirs from the text encoder).
  const torch::Tensor seq = torch::cat({queries, text}, 0);
  const torch::Tensor seq_pos = torch::cat({queries + query_pos, text}, 0);
  const torch::Tensor padding =
      torch::cat({torch::zeros({b, m}, text_padding.options()), text_padding}, 1);
  const torch::Tensor mixed = norm_self_->forward(seq + decoder_attend(self_attn_, seq_pos, seq_pos, seq, padding));
  queries = mixed.slice(0, 0, m);
  text = mixed.slice(0, m);
  // 2. Queries -> points.
  const torch::Tensor keyed = points + point_pos;
  queries = norm_query_->forward(queries + decoder_attend(query_to_points_, queries + query_pos, keyed, points));
  // 3. Points -> queries.
  points = norm_points_->forward(points + decoder_attend(points_to_query_, keyed, queries + query_pos, queries));
  // 4. Feed-forward on the queries.
  queries = norm_ffn_->forward(queries + ffn_->forward(queries));
}

GroundingDecoderImpl::GroundingDecoderImpl(const GroundingNetConfig& config)
    : use_sdf_(config.use_sdf), temperature_(config.align_temperature) {
  const int w = config.decoder_width;
  query_embed_ = register_parameter("query_embed", 0.02 * torch::randn({config.queries, w}));
  query_pos_ = register_parameter("query_pos", 0.02 * torch::randn({config.queries, w}));
  point_in_ = register_module("point_in", torch::nn::Linear(config.encoder_channels, w));
  text_in_ = register_module("text_in", torch::nn::Linear(config.text_width, w));
  pos_coords_ = register_module("pos_coords", decoder_mlp(3, w, w));
  if (use_sdf_) pos_sdf_ = register_module("pos_sdf", decoder_mlp(config.sdf_dim, w, w));
  for (int l = 0; l < config.decoder_layers; ++l) {
    layers_.push_back(register_module("layer" + std::to_string(l), GroundingDecoderLayer(config)));
  }
  align_query_ = register_module("align_query", torch::nn::Linear(w, config.align_dim));
  align_text_ = register_module("align_text", torch::nn::Linear(w, config.align_dim));
  // Focal-loss prior (RetinaNet, Lin et al. 2017): every token starts at
  // confidence 0.01, so the many negatives do not swamp the first steps.
  align_bias_ = register_parameter("align_bias", torch::full({1}, -4.6));
  box_head_ = register_module("box_head", decoder_mlp(w, w, 6));
  // Sizes start near 0.15 of the scene scale (softplus(-1.8)): object-sized,
  // not room-sized.
  {
    torch::NoGradGuard no_grad;
    auto* last = box_head_[2]->as<torch::nn::Linear>();
    last->bias.slice(0, 3, 6).fill_(-1.8);
  }
  mask_embed_ = register_module("mask_embed", decoder_mlp(w, w, w));
}

GroundingPrediction GroundingDecoderImpl::heads(const torch::Tensor& queries, const torch::Tensor& text,
                                                const torch::Tensor& points, const torch::Tensor& coords_norm,
                                                const SceneFrame& frame) {
  namespace F = torch::nn::functional;
  const auto unit = F::NormalizeFuncOptions().p(2).dim(-1);
  GroundingPrediction p;
  const torch::Tensor aq = F::normalize(align_query_->forward(queries), unit);  // [M,B,A]
  const torch::Tensor at = F::normalize(align_text_->forward(text), unit);     // [L,B,A]
  p.token_logits = torch::einsum("mba,lba->bml", {aq, at}) / temperature_ + align_bias_;
  p.mask_logits = torch::einsum("mbw,gbw->bmg", {mask_embed_->forward(queries), points});
  // Box centre: the mask-weighted mean of the vertex positions plus a
  // predicted offset, so boxes sit where the proposal's mask puts the object
  // (an MLP alone from the query regressed boxes far from any object after
  // 15 epochs here: oracle IoU 0.05); size from the head.
  const torch::Tensor box = box_head_->forward(queries).transpose(0, 1);  // [B,M,6]
  const torch::Tensor weights = torch::softmax(p.mask_logits, -1);        // [B,M,G]
  const torch::Tensor anchor = torch::einsum("bmg,gc->bmc", {weights, coords_norm});
  const torch::Tensor normalised = boxes_from_centre_size(anchor + box.slice(-1, 0, 3), box.slice(-1, 3, 6));
  const torch::Tensor centre = frame.centre.to(normalised.options()).repeat({2});
  p.boxes = normalised * frame.scale + centre;
  return p;
}

std::vector<GroundingPrediction> GroundingDecoderImpl::forward(const torch::Tensor& points,
                                                               const torch::Tensor& coords_norm,
                                                               const torch::Tensor& sdf, const torch::Tensor& text,
                                                               const torch::Tensor& text_padding,
                                                               const SceneFrame& frame) {
  const int64_t g = points.size(0), b = text.size(1);
  TORCH_CHECK(coords_norm.dim() == 2 && coords_norm.size(0) == g && coords_norm.size(1) == 3,
              "GroundingDecoder: coords_norm must be [", g, ",3], got ", coords_norm.sizes());
  torch::Tensor point_pos = pos_coords_->forward(coords_norm);
  if (use_sdf_) {
    TORCH_CHECK(sdf.defined() && sdf.size(0) == g, "GroundingDecoder: sdf must have ", g, " rows");
    point_pos = point_pos + pos_sdf_->forward(sdf);
  }
  point_pos = point_pos.unsqueeze(1);                                        // [G,1,W]
  torch::Tensor p = point_in_->forward(points).unsqueeze(1).expand({g, b, -1});  // [G,B,W]
  torch::Tensor t = text_in_->forward(text);                                 // [L,B,W]
  torch::Tensor q = query_embed_.unsqueeze(1).expand({-1, b, -1});           // [M,B,W]
  const torch::Tensor q_pos = query_pos_.unsqueeze(1);
  std::vector<GroundingPrediction> out;
  for (auto& layer : layers_) {
    layer->forward(q, q_pos, t, text_padding, p, point_pos);
    out.push_back(heads(q, t, p, coords_norm, frame));
  }
  return out;
}

}  // namespace higs
