// The losses of the grounding network (Sec. 3.3.1 and App. B.3 of the paper,
// following Locate-3D, McVay et al. 2025): the predictions of every decoder
// layer (deep supervision) are matched to the ground-truth objects by the
// Hungarian method with the cost
//   C[m,k] = -w_tok * (p_m . t_k) / |t_k| + w_l1 * |b_m - b_k|_1 - w_giou * GIoU(b_m, b_k),
// p_m the sigmoid token confidences of proposal m over the text positions,
// t_k the 0/1 mask of the words that name object k; then
//   token:  sigmoid focal loss (Lin et al. 2017) over every proposal and text
//           position (matched proposals towards t_k, the rest towards 0),
//   box:    L1 + (1 - GIoU) of the matched proposals,
//   mask:   binary cross-entropy + dice (Milletari et al. 2016, in the
//           form of Mask2Former, Cheng et al. 2021) of the matched
//           proposals' vertex logits against the object's vertex mask.
// Every term is normalised by the number of ground-truth objects in the
// batch (DETR's convention) and averaged over the decoder layers.
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/grounding/hungarian.h"

namespace higs {

struct GroundingLossConfig {
  // Matching cost weights (DETR's class 2, L1 5, GIoU 2).
  double match_token = 2.0, match_l1 = 5.0, match_giou = 2.0;
  // Loss weights (DETR's box weights; Mask2Former's mask weights 5 / 5).
  double token = 2.0, l1 = 5.0, giou = 2.0, mask_bce = 5.0, mask_dice = 5.0;
  // The relevance head of query selection against the union of the target
  // objects' vertex masks (BCE + dice, as the masks; counted once, not per
  // layer).
  double selection_bce = 5.0, selection_dice = 5.0;
  double focal_alpha = 0.25, focal_gamma = 2.0;

  static GroundingLossConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// One decoder layer's heads for a batch of B utterances over one scene of G
// vertices with M proposals and L text positions.
struct GroundingPrediction {
  torch::Tensor token_logits;  // [B,M,L]
  torch::Tensor boxes;         // [B,M,6] xyzxyz, metres
  torch::Tensor mask_logits;   // [B,M,G]
  // [B,G] per-vertex relevance before the first layer (query_selection;
  // the same tensor in every layer's prediction), else undefined.
  torch::Tensor selection_logits;
};

// The K objects an utterance refers to (K = 1 for referring expressions).
struct GroundingTarget {
  torch::Tensor boxes;        // [K,6] xyzxyz
  torch::Tensor token_mask;   // [K,L] 0/1: positions of the words that name the object
  torch::Tensor vertex_mask;  // [K,G] 0/1: vertices whose cell holds points of the object
  // L1 distances are divided by this length (the scene's SceneFrame::scale),
  // so the box terms weigh the same in small and large scenes, as DETR's
  // normalised box coordinates do. GIoU is scale-free already.
  double length_scale = 1.0;
};

struct GroundingLossTerms {
  torch::Tensor total;  // weighted sum, differentiable
  // Unweighted terms (detached scalars), averaged over the layers.
  double token = 0, l1 = 0, giou = 0, mask_bce = 0, mask_dice = 0;
  double selection_bce = 0, selection_dice = 0;  // 0 without selection logits
};

// Sigmoid focal loss per element: -alpha_t (1 - p_t)^gamma log(p_t), with
// p_t = p for target 1 and 1 - p for target 0 (alpha_t likewise). Same shapes.
torch::Tensor sigmoid_focal_loss(const torch::Tensor& logits, const torch::Tensor& targets, double alpha,
                                 double gamma);

// Dice loss per row: 1 - (2 sum(p t) + 1) / (sum p + sum t + 1), p = sigmoid.
// logits, targets: [K,G] -> [K].
torch::Tensor dice_loss(const torch::Tensor& logits, const torch::Tensor& targets);

// The Hungarian matching of batch element b of one layer (no gradient):
// rows = proposals, cols = target objects. text_valid: [B,L] bool.
Assignment match_proposals(const GroundingPrediction& prediction, int64_t b, const GroundingTarget& target,
                           const torch::Tensor& text_valid, const GroundingLossConfig& config);

// layers: the predictions of every decoder layer (at least one); targets: one
// per utterance (B); text_valid: [B,L] bool (false at padding). Throws
// c10::Error on shape mismatches.
GroundingLossTerms grounding_loss(const std::vector<GroundingPrediction>& layers,
                                  const std::vector<GroundingTarget>& targets, const torch::Tensor& text_valid,
                                  const GroundingLossConfig& config);

}  // namespace higs
