// Text encoder of the grounding network. No CLIP text tower runs here: each
// token takes a frozen word vector (for the synthetic world, its 768-d word
// embedding, the space its simulated VL features live in), a linear map to
// the text width plus a learned position embedding, then a small trainable
// transformer (post-norm encoder layers, no dropout) with padding masked.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/modules/transformercoder.h>
#include <torch/nn/pimpl.h>

#include "models/grounding/grounding_config.h"

namespace higs {

namespace synth {
class SemanticTable;
}

// Word vectors of a vocabulary from the synthetic world's table: categories
// and colours by their embeddings, other words by their hashed embedding,
// padding and unknown as zeros. -> [V, table.dim()] float32.
torch::Tensor synthetic_word_vectors(const TextVocabulary& vocabulary, const synth::SemanticTable& table);

class TextEncoderImpl : public torch::nn::Module {
 public:
  // word_vectors: [V, config.word_dim] float32 with V = vocabulary size (a
  // frozen buffer, saved with the weights).
  TextEncoderImpl(const GroundingNetConfig& config, const torch::Tensor& word_vectors);

  // tokens: [B,L] int64 ids with L <= max_tokens, padded with TextVocabulary::kPad.
  // returns: [L,B,text_width] (sequence first, as the attention layers take it).
  torch::Tensor forward(const torch::Tensor& tokens);
  // The frozen word vectors of the tokens: [B,L,word_dim] (rows of padding
  // and unknown tokens are 0).
  torch::Tensor word_vectors(const torch::Tensor& tokens) const;

 private:
  int64_t max_tokens_;
  torch::Tensor word_vectors_;  // buffer [V, word_dim]
  torch::nn::Linear project_{nullptr};
  torch::Tensor positions_;  // [max_tokens, text_width]
  torch::nn::TransformerEncoder transformer_{nullptr};
};

TORCH_MODULE(TextEncoder);

}  // namespace higs
