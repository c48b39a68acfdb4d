#include "models/grounding/grounding_decoder.h"

#include <torch/nn/functional/normalization.h>

#include "core/base/unit_rows.h"
#include "models/grounding/box_ops.h"
#include "models/grounding/candidate_comparison.h"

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

torch::Tensor select_spaced_vertices(const torch::Tensor& scores, const torch::Tensor& coords, int64_t m, double spacing) {
  const torch::Tensor s = scores.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const torch::Tensor c = coords.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t b = s.size(0), g = s.size(1), k = std::min(m, g);
  const int64_t candidates = std::min(g, std::max<int64_t>(64 * m, 1024));  // >= k
  const torch::Tensor order = std::get<1>(s.topk(candidates, 1)).contiguous();
  torch::Tensor out = torch::empty({b, k}, torch::kInt64);
  const float* xyz = c.data_ptr<float>();
  const double s2 = spacing * spacing;
  for (int64_t r = 0; r < b; ++r) {
    const int64_t* o = order.data_ptr<int64_t>() + r * candidates;
    std::vector<int64_t> kept;
    std::vector<char> used(size_t(candidates), 0);
    for (int64_t i = 0; i < candidates && int64_t(kept.size()) < k; ++i) {
      const float* p = xyz + 3 * o[i];
      bool far = true;
      for (int64_t j : kept) {
        const float* q = xyz + 3 * j;
        const double d2 = double(p[0] - q[0]) * (p[0] - q[0]) + double(p[1] - q[1]) * (p[1] - q[1]) +
                          double(p[2] - q[2]) * (p[2] - q[2]);
        if (d2 < s2) {
          far = false;
          break;
        }
      }
      if (far) {
        kept.push_back(o[i]);
        used[size_t(i)] = 1;
      }
    }
    for (int64_t i = 0; i < candidates && int64_t(kept.size()) < k; ++i) {
      if (!used[size_t(i)]) kept.push_back(o[i]);
    }
    std::copy(kept.begin(), kept.end(), out.data_ptr<int64_t>() + r * k);
  }
  return out.to(scores.device());
}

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
    : use_sdf_(config.use_sdf),
      query_selection_(config.query_selection),
      temperature_(config.align_temperature),
      similarity_channels_(config.similarity_channels) {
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
  if (similarity_channels_ > 0) {
    const int k = similarity_channels_;
    if (k > 1) token_weights_ = register_module("token_weights", torch::nn::Linear(w, k - 1));
    similarity_mlp_ = register_module("similarity_mlp", decoder_mlp(k, w, w));
    similarity_mask_ = register_module("similarity_mask", torch::nn::Linear(w, k));
    // Priors (as the focal prior of the token logits): the selection starts
    // as the training-free score 10 cos(f_g, e_target) - 5 (matches ~0.9,
    // other vertices ~0.05 in the synthetic world), every mask with
    // 10 cos(f_g, e_target) added (no offset: the Gaussian prior around the
    // query's vertex pushes the far vertices down).
    torch::NoGradGuard no_grad;
    similarity_mask_->weight.zero_();
    similarity_mask_->bias.zero_();
    similarity_mask_->bias[0] = 1.0;
    if (query_selection_) {
      similarity_selection_ = register_module("similarity_selection", torch::nn::Linear(k, 1));
      similarity_selection_->weight.zero_();
      similarity_selection_->weight[0][0] = 1.0;
      similarity_selection_->bias.fill_(-5.0);
    }
  }
  if (query_selection_) {
    points_to_text_ = register_module(
        "points_to_text",
        torch::nn::MultiheadAttention(torch::nn::MultiheadAttentionOptions(w, config.decoder_heads).dropout(0.0)));
    norm_text_fusion_ = register_module("norm_text_fusion", decoder_norm(w));
    selection_head_ = register_module("selection_head", torch::nn::Linear(w, 1));
    torch::NoGradGuard no_grad;
    if (similarity_channels_ > 0) {  // the similarity prior decides at first
      selection_head_->weight.zero_();
      selection_head_->bias.zero_();
    }
    mask_sigma_ = register_parameter("mask_sigma", torch::full({1}, std::log(std::expm1(0.4))));
    if (similarity_channels_ > 0) {
      relation_comparison_ = config.relation_comparison;
      const int64_t in = 4 * similarity_channels_ + (relation_comparison_ ? comparison_width(similarity_channels_) : 0);
      relation_mlp_ = register_module("relation_mlp", decoder_mlp(in, w, w));
    }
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
                                                const SceneFrame& frame, const torch::Tensor& similarity,
                                                const torch::Tensor& reference_d2, const torch::Tensor& reference_valid) {
  namespace F = torch::nn::functional;
  const auto unit = F::NormalizeFuncOptions().p(2).dim(-1);
  GroundingPrediction p;
  const torch::Tensor aq = F::normalize(align_query_->forward(queries), unit);  // [M,B,A]
  const torch::Tensor at = F::normalize(align_text_->forward(text), unit);     // [L,B,A]
  p.token_logits = torch::einsum("mba,lba->bml", {aq, at}) / temperature_ + align_bias_;
  p.mask_logits = torch::einsum("mbw,gbw->bmg", {mask_embed_->forward(queries), points});
  if (similarity.defined()) {
    p.mask_logits = p.mask_logits + torch::einsum("mbk,bgk->bmg", {similarity_mask_->forward(queries), similarity});
  }
  if (reference_d2.defined()) {
    // Gaussian prior around each selected query's vertex, in metres.
    const torch::Tensor sigma = torch::softplus(mask_sigma_).clamp_min(1e-3) / frame.scale;
    p.mask_logits = p.mask_logits - reference_d2 / (2 * sigma * sigma) *
                                        reference_valid.to(reference_d2.scalar_type()).view({1, -1, 1});
  }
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

torch::Tensor GroundingDecoderImpl::similarity_channels(const torch::Tensor& vertex_features,
                                                        const torch::Tensor& word_vectors, const torch::Tensor& text,
                                                        const torch::Tensor& text_padding,
                                                        const torch::Tensor& target_words) {
  namespace F = torch::nn::functional;
  const auto unit = F::NormalizeFuncOptions().p(2).dim(-1).eps(1e-8);
  const int64_t b = text.size(1);
  TORCH_CHECK(word_vectors.dim() == 3 && word_vectors.size(0) == b && word_vectors.size(1) == text.size(0) &&
                  word_vectors.size(2) == vertex_features.size(1),
              "GroundingDecoder: word_vectors must be [", b, ",", text.size(0), ",", vertex_features.size(1), "], got ",
              word_vectors.sizes());
  // cos(f_g, e_l) [B,G,L], scaled by 10 so that the MLP sees O(1) inputs
  // (category matches and mismatches differ by a few tenths).
  const torch::Tensor sim =
      torch::einsum("gd,bld->bgl", {unit_rows(vertex_features),
                                    F::normalize(word_vectors.to(vertex_features.scalar_type()), unit)});
  TORCH_CHECK(target_words.defined() && target_words.sizes() == text_padding.sizes(),
              "GroundingDecoder: target_words must be [B,L] like text_padding");
  // Channel 0: the mean over the target's words; the others: a learned
  // softmax over the tokens that are not padding.
  const torch::Tensor tw = target_words.to(sim.scalar_type());
  torch::Tensor weights = (tw / tw.sum(1, true).clamp_min(1)).unsqueeze(-1);  // [B,L,1]
  if (token_weights_) {
    const torch::Tensor scores =
        token_weights_->forward(text).transpose(0, 1).masked_fill(text_padding.unsqueeze(-1), -1e9);  // [B,L,K-1]
    weights = torch::cat({weights, torch::softmax(scores, 1)}, 2);
  }
  return torch::bmm(10.0 * sim, weights);  // [B,G,K]
}

torch::Tensor GroundingDecoderImpl::relation_features(const torch::Tensor& similarity, const torch::Tensor& coords_norm,
                                                      const torch::Tensor& reference,
                                                      const torch::Tensor& reference_d2, const torch::Tensor& picked) {
  const int64_t b = similarity.size(0), k = similarity.size(2), m = reference.size(1);
  const torch::Tensor w = torch::softmax(similarity, 1);                                   // [B,G,K]
  const torch::Tensor centre = torch::einsum("bgk,gc->bkc", {w, coords_norm});              // [B,K,3]
  const torch::Tensor offset = centre.unsqueeze(1) - reference.unsqueeze(2);                // [B,M,K,3]
  const torch::Tensor distance = torch::einsum("bmg,bgk->bmk", {(reference_d2 + 1e-12).sqrt(), w});  // [B,M,K]
  torch::Tensor f = torch::cat({offset.reshape({b, m, 3 * k}), distance}, 2);             // [B,M,4K]
  if (relation_comparison_) {
    // How much each candidate looks like the target: channel 0 at its vertex.
    const int64_t kp = picked.size(0);
    torch::Tensor look = torch::full({b, m}, -1e4, similarity.options());
    look.slice(1, 0, kp).copy_(similarity.select(2, 0).gather(1, picked.t()));
    f = torch::cat({f, candidate_comparison(look, offset, distance)}, 2);
  }
  return relation_mlp_->forward(f).transpose(0, 1);                                         // [M,B,W]
}

std::pair<torch::Tensor, torch::Tensor> GroundingDecoderImpl::initial_queries(const torch::Tensor& points,
                                                                              const torch::Tensor& point_pos,
                                                                              const torch::Tensor& selection,
                                                                              const torch::Tensor& coords_norm,
                                                                              double spacing, int64_t batch,
                                                                              torch::Tensor* picked) {
  const int64_t m = query_embed_.size(0), w = query_embed_.size(1);
  if (!query_selection_) return {query_embed_.unsqueeze(1).expand({-1, batch, -1}), query_pos_.unsqueeze(1)};
  // The ranking picks vertices; gradients reach the picked features, not the
  // choice (as DINO's query selection).
  const torch::Tensor top = select_spaced_vertices(selection, coords_norm, m, spacing).t();  // [k,B]
  const int64_t k = top.size(0);
  if (picked) *picked = top;
  const torch::Tensor rows = top.unsqueeze(-1).expand({k, batch, w});
  torch::Tensor q = points.gather(0, rows) + query_embed_.slice(0, 0, k).unsqueeze(1);
  torch::Tensor q_pos = point_pos.expand({-1, batch, -1}).gather(0, rows);
  if (k < m) {
    q = torch::cat({q, query_embed_.slice(0, k).unsqueeze(1).expand({-1, batch, -1})}, 0);
    q_pos = torch::cat({q_pos, query_pos_.slice(0, k).unsqueeze(1).expand({-1, batch, -1})}, 0);
  }
  return {q, q_pos};
}

std::vector<GroundingPrediction> GroundingDecoderImpl::forward(const torch::Tensor& points,
                                                               const torch::Tensor& coords_norm,
                                                               const torch::Tensor& sdf, const torch::Tensor& text,
                                                               const torch::Tensor& text_padding,
                                                               const SceneFrame& frame,
                                                               const torch::Tensor& vertex_features,
                                                               const torch::Tensor& word_vectors,
                                                               const torch::Tensor& target_words) {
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
  torch::Tensor similarity;
  if (similarity_channels_ > 0) {
    TORCH_CHECK(vertex_features.defined() && vertex_features.size(0) == g,
                "GroundingDecoder: similarity channels need the vertices' features [", g, ",D]");
    similarity = similarity_channels(vertex_features, word_vectors, t, text_padding, target_words);
    p = p + similarity_mlp_->forward(similarity).transpose(0, 1);
  }
  torch::Tensor selection;
  if (query_selection_) {
    p = norm_text_fusion_->forward(p + decoder_attend(points_to_text_, p + point_pos, t, t, text_padding));
    selection = selection_head_->forward(p).squeeze(-1).t();  // [B,G]
    if (similarity.defined()) selection = selection + similarity_selection_->forward(similarity).squeeze(-1);
  }
  torch::Tensor picked, reference_d2, reference_valid;
  auto [q, q_pos] = initial_queries(p, point_pos, selection, coords_norm, min_query_spacing_m_ / frame.scale, b,
                                    query_selection_ ? &picked : nullptr);
  if (picked.defined()) {
    const int64_t m = q.size(0), k = picked.size(0);
    torch::Tensor reference = torch::zeros({b, m, 3}, coords_norm.options());
    reference.slice(1, 0, k).copy_(coords_norm.index_select(0, picked.t().reshape({-1})).view({b, k, 3}));
    reference_valid = torch::zeros({m}, coords_norm.options());
    reference_valid.slice(0, 0, k).fill_(1.0);
    reference_d2 = (reference.unsqueeze(2) - coords_norm.unsqueeze(0).unsqueeze(0)).pow(2).sum(-1);  // [B,M,G]
    if (relation_mlp_) {
      q = q + relation_features(similarity, coords_norm, reference, reference_d2, picked) *
                  reference_valid.view({-1, 1, 1});
    }
  }
  std::vector<GroundingPrediction> out;
  for (auto& layer : layers_) {
    layer->forward(q, q_pos, t, text_padding, p, point_pos);
    out.push_back(heads(q, t, p, coords_norm, frame, similarity, reference_d2, reference_valid));
    out.back().selection_logits = selection;
  }
  return out;
}

}  // namespace higs
