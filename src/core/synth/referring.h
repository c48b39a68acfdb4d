// Sr3D/Nr3D-style referring expressions over a synthetic IndoorScene
// (docs/ARCHITECTURE.md; the paper grounds Sr3D, Nr3D and ScanRefer queries,
// Sec. 4.3 and the evaluation). Only unambiguous expressions are produced:
// exactly one object with the target's name satisfies the relation, every
// other one clearly does not (a margin keeps borderline cases out), at least
// `min_distractors` other objects share the target's name -- its category, or
// category and colour when the colour is said (as in Sr3D, where every
// utterance has same-class distractors) -- and every anchor is named
// uniquely by its category or by colour + category.
//
// Relations (Utterance::relation, text templates; {T} target, {A} anchor):
//   closest   "the {T} closest to / nearest to the {A}"   centre distance, argmin
//   farthest  "the {T} farthest from / furthest from the {A}"  argmax
//   next_to   "the {T} next to / beside the {A}"         AABB gap <= next_to_max_gap_m
//   on        "the {T} on / on top of the {A}"           support_id, or bottom face
//             on the anchor's top (contact_tol_m) with the target's xy centre over it
//   under     "the {T} under / below the {A}"            the anchor is on the target, or
//             the target lies below the anchor's top inside its footprint (a box under a table)
//   left_of   "the {T} to the left of / left of the {A}"
//   right_of  "the {T} to the right of / right of the {A}"
//             Viewpoint: an observer stands in front of the anchor (front = +x
//             rotated by yaw_rad) and looks at it, so the observer's right is
//             the world direction (-sin yaw, cos yaw) -- the anchor's own left.
//             Only anchors of `oriented_categories` (they have a front).
//   between   "the {T} between the {A1} and the {A2}"    xy centre near the segment
//             A1-A2, at least between_inset_m from either end
//   biggest   "the biggest / largest {T}"                AABB volume, argmax
//   smallest  "the smallest / tiniest {T}"               argmin
// Names: "{colour} {category}" with '_' written as a space ("the red trash can").
// The colour is added to the target only when the category alone is ambiguous
// and the colour alone is not enough (several objects of that colour and
// category remain, among which the relation decides).
#pragma once
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/synth/types.h"

namespace higs::synth {

struct ReferringConfig {
  uint64_t seed = 11;                // phrasing variants and subsampling
  double next_to_max_gap_m = 0.5;
  double next_to_margin_m = 0.3;     // distractors must be farther than max gap + margin
  double extreme_margin_m = 0.3;     // closest/farthest: runner-up at least this much worse
  double contact_tol_m = 0.05;       // on/under: vertical contact and footprint tolerance
  double side_min_offset_m = 0.3;    // left/right: lateral offset of the target centre
  double side_margin_m = 0.2;        // distractors: lateral offset <= min offset - margin
  double side_max_distance_m = 3.0;  // left/right only near the anchor (xy centre distance)
  double between_max_offset_m = 0.6; // xy distance of the target centre to segment A1-A2
  double between_inset_m = 0.3;      // projection at least this far from both anchors
  double between_margin_m = 0.3;
  double size_margin_ratio = 0.25;   // biggest/smallest: volumes differ by this ratio
  int min_distractors = 1;
  int max_per_relation = 0;          // 0 = keep all; else a seeded subsample per relation
  bool use_colors = true;
  int train_percent = 80;            // split by scene seed: train / val / rest test
  int val_percent = 10;
  std::vector<std::string> relations = {"closest", "farthest", "next_to", "on", "under",
                                        "left_of", "right_of", "between", "biggest",
                                        "smallest"};
  std::vector<std::string> oriented_categories = {
      "chair", "sofa", "armchair", "bed", "desk", "cabinet", "shelf", "bookshelf",
      "wardrobe", "dresser", "nightstand", "monitor", "tv", "bench"};

  static ReferringConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;
};

// All relation names, in generation order.
const std::vector<std::string>& referring_relations();

struct NounPhrase {
  std::string category;
  std::string color;  // empty: the name does not mention a colour
};

struct ReferringQuery {
  std::string relation;
  NounPhrase target;
  std::vector<NounPhrase> anchors;  // 0 (superlatives), 1, or 2 (between)
};

// How a query resolves in a scene.
struct Resolution {
  bool anchors_unique = false;  // every anchor names exactly one object
  std::vector<int> anchor_ids;  // one per anchor when anchors_unique
  int candidates = 0;           // objects named like the target (anchors excluded)
  int same_category = 0;        // objects of the target's category (anchors excluded)
  std::vector<int> matches;     // candidates that satisfy the relation
  std::vector<int> unclear;     // candidates too near the decision boundary
  // Unique anchors, exactly one match, no unclear candidate, and at least
  // min_distractors other objects named like the target (so the relation is
  // needed: "the red chair" alone must not already single the target out).
  bool unambiguous(int min_distractors) const {
    return anchors_unique && matches.size() == 1 && unclear.empty() &&
           candidates >= 1 + min_distractors;
  }
};

// Ids of the objects a name fits (an empty colour fits any colour).
std::vector<int> objects_named(const IndoorScene& scene, const NounPhrase& name);

// Evaluates the query over every object named like its target.
Resolution resolve(const IndoorScene& scene, const ReferringQuery& query,
                   const ReferringConfig& config);

// Text of a query with phrasing variant `variant` (0 or 1).
std::string render_text(const ReferringQuery& query, int variant = 0);

// Reads the structured query back from an utterance's text and relation,
// using the scene's categories and colours. Throws higs::Error when the text
// does not follow the templates above.
ReferringQuery parse_utterance(const IndoorScene& scene, const Utterance& utterance);

// "train", "val" or "test", from a stable hash of the scene seed.
std::string split_for_seed(uint64_t scene_seed, const ReferringConfig& config);

// Every unambiguous expression of the configured relations (or a seeded
// subsample, see max_per_relation), deterministic for (scene, config).
std::vector<Utterance> generate_utterances(const IndoorScene& scene,
                                           const ReferringConfig& config);

// utterances.json:
//   {"format": "higs-utterances", "version": 1, "scene_seed": 12,
//    "utterances": [{"text": "the red chair next to the table", "relation": "next_to",
//                    "target_id": 4, "anchor_ids": [1], "split": "train"}, ...]}
struct UtteranceSet {
  uint64_t scene_seed = 0;
  std::vector<Utterance> utterances;
};
void write_utterances_json(const std::string& path, const UtteranceSet& set);
// Throws higs::Error naming the file and the offending entry/key.
UtteranceSet read_utterances_json(const std::string& path);

}  // namespace higs::synth
