#include "models/grounding/text_encoder.h"


#include "core/base/tensor_check.h"
#include "core/synth/semantics.h"

namespace higs {

torch::Tensor synthetic_word_vectors(const TextVocabulary& vocabulary, const synth::SemanticTable& table) {
  torch::Tensor out = torch::zeros({vocabulary.size(), table.dim()});
  for (int64_t i = 2; i < vocabulary.size(); ++i) {
    const std::string& w = vocabulary.word(i);
    out[i] = table.is_color(w) ? table.color_embedding(w) : table.category_embedding(w);
  }
  return out;
}

TextEncoderImpl::TextEncoderImpl(const GroundingNetConfig& config, const torch::Tensor& word_vectors)
    : max_tokens_(config.max_tokens) {
  check_tensor(word_vectors, "TextEncoder: word_vectors", {config.vocabulary.size(), config.word_dim},
               torch::kFloat32);
  word_vectors_ = register_buffer("word_vectors", word_vectors.clone());
  project_ = register_module("project", torch::nn::Linear(config.word_dim, config.text_width));
  positions_ = register_parameter("positions", 0.02 * torch::randn({config.max_tokens, config.text_width}));
  const auto layer = torch::nn::TransformerEncoderLayerOptions(config.text_width, config.text_heads)
                         .dim_feedforward(config.ffn_multiplier * config.text_width)
                         .dropout(0.0);
  transformer_ = register_module(
      "transformer", torch::nn::TransformerEncoder(torch::nn::TransformerEncoderOptions(layer, config.text_layers)));
}

torch::Tensor TextEncoderImpl::word_vectors(const torch::Tensor& tokens) const {
  return word_vectors_.index_select(0, tokens.reshape({-1})).view({tokens.size(0), tokens.size(1), -1});
}

torch::Tensor TextEncoderImpl::forward(const torch::Tensor& tokens) {
  TORCH_CHECK(tokens.dim() == 2 && tokens.scalar_type() == torch::kInt64 && tokens.size(1) >= 1 &&
                  tokens.size(1) <= max_tokens_,
              "TextEncoder: tokens must be [B,L] int64 with 1 <= L <= ", max_tokens_, ", got ", tokens.sizes());
  const int64_t b = tokens.size(0), l = tokens.size(1);
  TORCH_CHECK(tokens.min().item<int64_t>() >= 0 && tokens.max().item<int64_t>() < word_vectors_.size(0),
              "TextEncoder: token id outside the vocabulary");
  const torch::Tensor words = word_vectors_.index_select(0, tokens.reshape({-1})).view({b, l, -1});
  const torch::Tensor x = project_->forward(words.to(positions_.scalar_type())) + positions_.slice(0, 0, l);
  const torch::Tensor padding = tokens.eq(TextVocabulary::kPad);  // [B,L], true = ignored
  return transformer_->forward(x.transpose(0, 1), {}, padding);
}

}  // namespace higs
