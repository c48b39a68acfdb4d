// Training-free grounding with the relation applied by geometry. The
// grounding networks read the object's name from the map but pick between
// the objects so named at about chance (bench_grounding, "outcomes"), while
// the relations of Sr3D-style queries are geometric facts about boxes.
// Here the query is split into target, relation and anchors
// (spatial_query.h); each phrase is grounded on its own by similarity
// (free_grounding.h): the anchor is its phrase's best box, the candidates
// are the target phrase's boxes (every object that looks like the target,
// those on an anchor excluded), and the relation, measured on the boxes,
// orders the candidates (relation_fit). Without a relation, or when the
// phrases find no box, this is similarity grounding of the whole text.
#pragma once
#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/grounding/free_grounding.h"
#include "models/grounding/spatial_query.h"

namespace higs {

struct RelationalGroundingConfig {
  // Candidates: target boxes whose score mass is at least this share of
  // the best one's (stray specks of a look-alike do not compete).
  double min_mass_ratio = 0.1;
  double anchor_iou = 0.25;     // a candidate with this IoU with an anchor is the anchor
  double between_inset_m = 0.3; // "between": kept this far inside the anchor-anchor segment's ends
  // "left of" / "right of": find the anchor's front from the surface around
  // its box (anchor_front.h); false, or no front found: nearest the anchor.
  bool orient_anchors = true;

  static RelationalGroundingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct BoxExtent {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector2d front = Eigen::Vector2d::Zero();  // unit xy direction the object faces; zero = unknown
};

// "left_of" or "right_of": the relations measured with the anchor's front.
bool is_side_relation(const std::string& relation);

// How well `target` stands in `relation` (spatial_relations()) to the
// anchors (as many as the relation takes), higher is better, in metres
// (biggest and smallest: log volume):
//   closest/farthest  -/+ distance between the box centres
//   next_to           -gap between the boxes (0 when they touch)
//   on                -(|target bottom - anchor top| + how far the target's
//                     xy centre is outside the anchor's footprint)
//   under             -(how far the target's top is above the anchor's top +
//                     the target's xy centre outside the anchor's footprint)
//   left_of/right_of  with the anchor's front known: min(lateral, 0.3) -
//                     0.1 * distance, lateral = how far the target's centre
//                     lies to that side of the anchor's, as seen facing the
//                     anchor (right = front turned 90 degrees counter-
//                     clockwise), distance between the centres: 0.3 m to the
//                     side counts as beside, then the nearest wins; without
//                     a front, -distance (near the anchor is all that is kept)
//   between           -(xy distance of the target's centre from the segment
//                     between the anchors' centres + how far its projection
//                     falls within between_inset_m of either end)
//   biggest/smallest  +/- log of the box volume
// Throws higs::Error for an unknown relation or the wrong number of anchors.
double relation_fit(const std::string& relation, const BoxExtent& target, const std::vector<BoxExtent>& anchors,
                    const RelationalGroundingConfig& config);

struct RelationalGroundingResult {
  SpatialQuery query;
  std::vector<GroundedBox> boxes;    // best first: the candidates by relation fit, or similarity's boxes
  std::vector<double> fit;           // relation_fit of each box (empty when no relation was applied)
  std::vector<GroundedBox> anchors;  // the box each anchor phrase found
  Eigen::Vector2d anchor_front = Eigen::Vector2d::Zero();  // left/right: the first anchor's front (zero = unknown)
  bool applied = false;              // the relation ordered the boxes
  torch::Tensor scores;              // [N] the target phrase's (or the whole text's) similarity per point
};

// Embeds a phrase in the VL features' space ([D] float32).
using TextEmbedder = std::function<torch::Tensor(const std::string&)>;

// points [N,3] float32; unit_features [N,D] float32 with unit rows (a
// VlField's decoded features, normalised). `grouping` is similarity's
// grouping, used for every phrase. Throws what parse_spatial_query and the
// embedder throw.
RelationalGroundingResult ground_relational(const torch::Tensor& points, const torch::Tensor& unit_features,
                                            const std::string& text, const TextEmbedder& embed,
                                            const FreeGroundingConfig& grouping,
                                            const RelationalGroundingConfig& config);

}  // namespace higs
