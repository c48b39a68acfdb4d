// Simulated vision-language features for the synthetic world (docs/ARCHITECTURE.md).
//
// No CLIP/SAM model can run here, so every word of a small vocabulary gets a
// fixed, seeded unit embedding, and an object's feature is a noisy mix of its
// category and colour embeddings, constant over its mask -- the way
// SAM-mask + CLIP lifting (paper Sec. 4.3, App. B) hands one feature to every
// pixel of a mask.
//
// Correlation structure (a caricature of CLIP's text space, where "desk" is
// closer to "table" than to "plant pot"):
//   category(w) = normalise(a * G(group) + b * S(group/subgroup) + c * U(w)),
//   with a = group_weight, b = subgroup_weight, c = sqrt(1 - a^2 - b^2) and
//   G, S, U independent random unit vectors (near-orthogonal in 768-d). So
//   cos(same subgroup) ~ a^2 + b^2 (0.33 by default), cos(same group, other
//   subgroup) ~ a^2 (0.12), cos(other group) ~ 0 (+- 1/sqrt(768)).
//   Colours use one level of groups (warm / cool / neutral), cos ~ 0.16.
// Words outside the vocabulary get U(w) alone, seeded by the FNV-1a hash of
// the word, so a scene generator may use any category name; add_category()
// puts a new name into the group structure.
//
// Vocabulary (group/subgroup: words):
//   furniture/surface: table, desk, coffee_table, nightstand, counter
//   furniture/seat:    chair, sofa, armchair, stool, bench
//   furniture/bed:     bed
//   furniture/storage: shelf, bookshelf, cabinet, wardrobe, dresser
//   electronics/screen: monitor, tv;  electronics/computer: laptop, keyboard
//   electronics/lighting: lamp
//   container/box: box;  container/bin: trash_can, basket;  container/pot: plant_pot, vase
//   decor/plant: plant;  decor/soft: pillow, rug;  decor/wall: picture, mirror;  decor/toy: ball
//   structure/vertical: wall, door, window;  structure/horizontal: floor, ceiling
// Colours (group: words): warm: red, orange, yellow, pink, brown;
//   cool: green, blue, purple, cyan, teal;  neutral: white, black, gray (alias grey), beige.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/synth/types.h"

namespace higs::synth {

struct SemanticConfig {
  uint64_t seed = 0x48494753u;   // fixed default ("HIGS"): the shipped table
  int64_t dim = 768;             // CLIP ViT-L/14 width, as in the paper
  double category_weight = 0.8;  // object / phrase feature = normalise(w_c*cat + w_k*colour)
  double color_weight = 0.2;
  double group_weight = 0.35;     // a, see above
  double subgroup_weight = 0.45;  // b
  double color_group_weight = 0.4;
  // Text: noun phrases after the first (the anchors of "the chair next to the
  // table") enter the sentence embedding with this weight; the first has 1.
  double anchor_weight = 0.3;
  // Feature noise, as the expected norm of the noise vector next to the unit
  // signal (so cos(noisy, clean) ~ 1/sqrt(1 + s^2) whatever the dimension):
  // one draw per object (view-independent bias of the lifted feature) plus
  // one per object and frame (view-dependent jitter).
  double object_noise_std = 0.2;
  double frame_noise_std = 0.1;

  static SemanticConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

class SemanticTable {
 public:
  explicit SemanticTable(const SemanticConfig& config = SemanticConfig());

  const SemanticConfig& config() const { return config_; }
  int64_t dim() const { return config_.dim; }

  // Puts a category word into the group structure (group / subgroup names
  // are free; new names make new groups). Replaces an existing entry.
  void add_category(const std::string& word, const std::string& group,
                    const std::string& subgroup);
  void add_color(const std::string& word, const std::string& group);

  bool is_category(const std::string& word) const;
  bool is_color(const std::string& word) const;
  std::vector<std::string> categories() const;  // sorted
  std::vector<std::string> colors() const;      // sorted

  // Unit embeddings, [D] float32. A word outside the vocabulary gets its
  // hashed embedding (deterministic). Colour aliases (grey) resolve first.
  torch::Tensor category_embedding(const std::string& word) const;
  torch::Tensor color_embedding(const std::string& word) const;

  // Background class feature (wall / floor / ceiling), noise-free, [D].
  // Throws for kNoHit (no surface, no feature).
  torch::Tensor background_embedding(BackgroundId id) const;

  // Noise-free object feature: normalise(w_c*cat + w_k*colour), [D] float32.
  // An empty colour contributes nothing.
  torch::Tensor clean_object_feature(const std::string& category,
                                     const std::string& color) const;

  // Object feature with Gaussian noise of relative norm noise_std drawn from
  // noise_seed, normalised: [D] float32.
  torch::Tensor object_feature(const SynthObject& obj, uint64_t noise_seed,
                               double noise_std) const;
  torch::Tensor background_feature(BackgroundId id, uint64_t noise_seed,
                                   double noise_std) const;

  // Feature that pixels of scene id `id` (object >= 0 or background < -1)
  // carry in frame `frame_index`: clean feature + object-level noise (seeded
  // by scene seed and id) + frame-level noise (also by frame index). [D].
  torch::Tensor instance_feature(const IndoorScene& scene, int id,
                                 int64_t frame_index) const;

  // Sentence embedding of a query, [D] float32 unit norm. Words are lower
  // cased, '_' and '-' read as spaces, plural endings stripped; stop words and
  // relation words (closest, left, between, ...) skipped. Consecutive content
  // words form one noun phrase whose name is the words joined by '_'
  // ("trash cans" -> trash_can); a colour word qualifies the next noun
  // phrase (or the previous one when none follows). Phrase k embeds like an
  // object (w_c*cat + w_k*colour, normalised) and enters with weight 1 for
  // the first phrase and anchor_weight after. Throws when no content word.
  torch::Tensor text_embedding(const std::string& phrase) const;

  // The noun phrases text_embedding finds, as (category, colour) pairs.
  std::vector<std::pair<std::string, std::string>> parse_phrases(
      const std::string& phrase) const;

 private:
  Eigen::VectorXd word_vector(const std::string& key) const;
  Eigen::VectorXd category_vector(const std::string& word) const;
  Eigen::VectorXd color_vector(const std::string& word) const;
  Eigen::VectorXd mix(const std::string& category, const std::string& color) const;
  Eigen::VectorXd noise(uint64_t seed, double noise_std) const;

  SemanticConfig config_;
  std::map<std::string, std::pair<std::string, std::string>> category_groups_;
  std::map<std::string, std::string> color_groups_;
};

// Per-frame mask features for higs::Frame::instance / instance_features.
// Rows are the distinct scene ids present in the id image (kNoHit excluded)
// in ascending order: background classes (ceiling -4, floor -3, wall -2)
// first, then objects by instance id; row_ids[k] is the scene id of row k.
struct FrameSemantics {
  torch::Tensor instance;           // [H,W] int32, row of instance_features, -1 = none
  torch::Tensor instance_features;  // [K,D] float32, unit rows
  std::vector<int> row_ids;         // [K] scene id per row
};

// id_image: [H,W] int32 scene ids as the renderer writes them (objects >= 0,
// BackgroundId < 0). Throws higs::Error naming `source` for an id that is not
// in the scene.
FrameSemantics frame_semantics(const SemanticTable& table, const IndoorScene& scene,
                               const torch::Tensor& id_image, int64_t frame_index,
                               const std::string& source = "");

}  // namespace higs::synth
