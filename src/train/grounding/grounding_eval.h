// Accuracy of a grounding network on prepared rooms (the paper's Table 2
// protocol): the top-1 box of every utterance against its target's
// ground-truth box; Acc@25 / Acc@50 = share with IoU >= 0.25 / 0.5, overall
// and per relation, and the time per query (scene encoding shared by a
// room's queries is included, divided over them). The box is the
// network's answer_box. Diagnostics beside the protocol: the same top-1
// proposal's box from the box head, from its mask on the lattice (grown by
// half a cell) and from its mask moved onto the map's surface (whatever the
// network reads; a cloud's rows are on the surface already), the best of
// the M proposals' answer boxes (an upper bound for the choice among them),
// and how often the top-1 proposal's most probable vertex lies on the
// target (right object, whatever its box). What every answer box landed on
// (GroundingOutcomes) separates the name from the relation: a box on an
// object named like the target but not the target has the name right and
// the relation wrong, and a uniform pick among the named objects sets the
// accuracy that knowing only the name earns.
#pragma once
#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/grounding/grounding_net.h"
#include "models/grounding/grounding_tally.h"
#include "models/grounding/similarity_prior.h"
#include "train/grounding/grounding_rooms.h"

namespace higs {

// Objects an utterance names like its target (its category, and its colour
// when it says one; anchors excluded, the target included), the referring
// generator's distractor rule.
std::vector<int> objects_named_like_target(const GroundingRoom& room, size_t utterance);

struct GroundingOutcomes {
  GroundingTally named;   // best IoU over the objects named like the target
  int on_anchor = 0;      // IoU >= 0.25 with an anchor
  double chance_sum = 0;  // sum over utterances of 1 / (objects named like the target)
  int n = 0;
  double chance() const { return n ? chance_sum / n : 0.0; }
  double anchor_rate() const { return n ? double(on_anchor) / n : 0.0; }
  // {"named": tally, "on_anchor": rate, "chance": rate}
  Json to_json() const;
};

struct GroundingEvaluation {
  GroundingTally all;
  std::map<std::string, GroundingTally> by_relation;
  GroundingTally head_box;     // top-1 proposal, the box head's box
  GroundingTally lattice_box;  // top-1 proposal, mask_box on the lattice
  GroundingTally surface_box;  // top-1 proposal, mask_box on the surface
  GroundingTally oracle;       // best IoU among the M proposals' answer boxes
  GroundingOutcomes outcomes;  // what the answer boxes landed on
  std::vector<double> answer_iou;  // every recorded answer's IoU, in the order recorded (rooms, then utterances)
  int on_target = 0;        // top-1 proposal's peak vertex in the target's vertex mask
  double ms_per_query = 0;
  double on_target_rate() const { return all.n ? double(on_target) / all.n : 0.0; }
  Json to_json() const;
};

// Scores one answer box of utterance `utterance` of `room`: all,
// by_relation, outcomes and answer_iou. Returns its IoU with the target.
double record_answer(GroundingEvaluation& e, const GroundingRoom& room, size_t utterance, const Eigen::Vector3d& min,
                     const Eigen::Vector3d& max);

// Runs the network (eval mode, no gradient) over every utterance of the
// rooms, `batch` queries per decoder call. vl_decoder: decodes the rooms'
// grid features for a network that reads decoded ones (not needed when the
// rooms hold decoded features already, decode_grounding_rooms).
// prior: training-free grounding's boxes per room and utterance (the rooms'
// order); when given, the answer is the one of them the network chooses
// (choose_with_similarity_prior), and the diagnostics are those of the
// proposal that chose.
using PriorBoxes = std::vector<std::vector<std::vector<GroundedBox>>>;
GroundingEvaluation evaluate_grounding(GroundingNet& net, const std::vector<GroundingRoom>& rooms, int batch = 16,
                                       VlDecoder vl_decoder = nullptr, const PriorBoxes* prior = nullptr,
                                       const SimilarityPriorConfig& prior_config = {});

}  // namespace higs
