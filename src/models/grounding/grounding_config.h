// Sizes of the SDF-guided grounding network (Sec. 3.3.1, App. B.3 of the
// paper): the FPT encoder over the fine-level vertices, the text encoder and
// the Locate-3D-style decoder. Two presets: paper() (Locate-3D's decoder: 256
// queries, 8 layers, width 768, 12 heads; an encoder of the same width) and
// cpu(), the default, sized so that one epoch over ~30 rooms takes about a
// minute on two CPU cores (the decoder's cost grows with vertices x
// utterances x width^2 per layer; widths 64, 3 decoder layers, 4096 vertices).
#pragma once
#include <string>

#include "core/base/config.h"
#include "models/grounding/text_tokenizer.h"

namespace higs {

struct GroundingNetConfig {
  // Inputs per vertex.
  int vl_dim = 128;     // f_i: VL grid features of both levels (2 x 64); 768 for a raw lifted cloud
  int sdf_dim = 8;      // d_i: SDF grid features of both levels (2 x 4)
  bool use_sdf = true;  // false: the "--no-sdf" ablation (no delta_sdf, no MLP(d_i) in pe)
  // Vertices read per scene: larger scenes are subsampled uniformly (a fresh
  // draw every training step, a fixed one at inference), neighbours found
  // among the kept vertices. A room's fine level holds ~50k vertices; the
  // decoder keeps [vertices x queries-batch x width] activations per layer.
  int max_vertices = 4096;
  // Encoder: FPT blocks over the fine lattice.
  int encoder_channels = 64;
  int encoder_blocks = 2;
  int encoder_heads = 4;
  // Text: frozen word vectors (word_dim) -> trainable transformer.
  int word_dim = 768;
  int max_tokens = 24;  // L_max: longer queries are truncated
  int text_width = 64;
  int text_layers = 2;
  int text_heads = 4;
  // Decoder (Locate-3D's structure).
  int queries = 16;  // M
  int decoder_width = 64;
  int decoder_layers = 3;
  int decoder_heads = 4;
  int ffn_multiplier = 2;
  int align_dim = 32;               // token-alignment projection width
  double align_temperature = 0.07;  // MDETR's contrastive-alignment temperature
  TextVocabulary vocabulary;        // saved with the weights

  static GroundingNetConfig cpu();
  static GroundingNetConfig paper();

  static GroundingNetConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

}  // namespace higs
