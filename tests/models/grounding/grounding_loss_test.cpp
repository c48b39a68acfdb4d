// Focal and dice losses against hand-computed values, and the matched loss:
// the matching picks the proposal that fits, and terms are zero where they
// should be.
#include "models/grounding/grounding_loss.h"

#include <gtest/gtest.h>

#include <cmath>

namespace higs {
namespace {

TEST(GroundingLoss, FocalLossOfHandValues) {
  const torch::Tensor logits = torch::tensor({0.0, 0.0, std::log(3.0)}, torch::kFloat64);
  const torch::Tensor targets = torch::tensor({1.0, 0.0, 1.0}, torch::kFloat64);
  const torch::Tensor f = sigmoid_focal_loss(logits, targets, 0.25, 2.0);
  const double ln2 = std::log(2.0);
  EXPECT_NEAR(f[0].item<double>(), 0.25 * 0.25 * ln2, 1e-12);  // p = 0.5, target 1
  EXPECT_NEAR(f[1].item<double>(), 0.75 * 0.25 * ln2, 1e-12);  // p = 0.5, target 0
  // p = 0.75, target 1: 0.25 * 0.25^2 * -log(0.75).
  EXPECT_NEAR(f[2].item<double>(), 0.25 * 0.0625 * -std::log(0.75), 1e-12);
}

TEST(GroundingLoss, DiceLossOfHandValues) {
  // p = (0.75, 0.75), t = (1, 0): 1 - (2 * 0.75 + 1) / (1.5 + 1 + 1).
  const torch::Tensor logits = torch::full({1, 2}, std::log(3.0), torch::kFloat64);
  const torch::Tensor targets = torch::tensor({{1.0, 0.0}}, torch::kFloat64);
  EXPECT_NEAR(dice_loss(logits, targets)[0].item<double>(), 1.0 - 2.5 / 3.5, 1e-12);
}

// Three proposals over four text positions (the last is padding) and five
// vertices; proposal 1 predicts the target box exactly.
struct LossFixture {
  GroundingPrediction p;
  GroundingTarget t;
  torch::Tensor valid = torch::tensor({{true, true, true, false}});
  LossFixture() {
    p.boxes = torch::tensor({{{0., 0., 0., 1., 1., 1.}, {2., 2., 0., 3., 3., 1.}, {5., 5., 5., 6., 6., 7.}}},
                            torch::kFloat64);
    p.token_logits = torch::full({1, 3, 4}, -8.0, torch::kFloat64);
    p.token_logits[0][1][1] = 8.0;
    p.mask_logits = torch::full({1, 3, 5}, -20.0, torch::kFloat64);
    p.mask_logits[0][1][2] = 20.0;
    t.boxes = torch::tensor({{2., 2., 0., 3., 3., 1.}}, torch::kFloat64);
    t.token_mask = torch::tensor({{0., 1., 0., 0.}}, torch::kFloat64);
    t.vertex_mask = torch::tensor({{0., 0., 1., 0., 0.}}, torch::kFloat64);
  }
};

TEST(GroundingLoss, MatchingPicksTheFittingProposal) {
  LossFixture f;
  const Assignment a = match_proposals(f.p, 0, f.t, f.valid, GroundingLossConfig());
  ASSERT_EQ(a.rows.size(), 1u);
  EXPECT_EQ(a.rows[0], 1);
  EXPECT_EQ(a.cols[0], 0);
}

TEST(GroundingLoss, PerfectPredictionHasNearZeroTerms) {
  LossFixture f;
  const GroundingLossTerms t = grounding_loss({f.p, f.p}, {f.t}, f.valid, GroundingLossConfig());
  EXPECT_NEAR(t.l1, 0.0, 1e-12);
  EXPECT_NEAR(t.giou, 0.0, 1e-12);
  EXPECT_LT(t.token, 1e-3);
  EXPECT_LT(t.mask_bce, 1e-6);
  EXPECT_LT(t.mask_dice, 1e-6);  // 1 - (2 + 1) / (1 + 1 + 1)
  // A wrong box costs L1 and GIoU.
  f.p.boxes[0][1] = torch::tensor({2.5, 2., 0., 3.5, 3., 1.}, torch::kFloat64);
  const GroundingLossTerms w = grounding_loss({f.p}, {f.t}, f.valid, GroundingLossConfig());
  EXPECT_NEAR(w.l1, 1.0, 1e-12);
  EXPECT_NEAR(w.giou, 1.0 - (1.0 / 3.0 - 0.0), 1e-9);  // IoU 0.5/1.5, enclosing = union
  EXPECT_GT(w.total.item<double>(), t.total.item<double>());
}

TEST(GroundingLoss, SelectionTermOfHandValues) {
  // Selection logits over the five vertices, counted once (not per layer):
  // BCE mean and dice against the target's vertex mask.
  LossFixture f;
  const GroundingLossTerms none = grounding_loss({f.p, f.p}, {f.t}, f.valid, GroundingLossConfig());
  EXPECT_EQ(none.selection_bce, 0.0);
  f.p.selection_logits = torch::tensor({{0.0, 0.0, std::log(3.0), 0.0, 0.0}}, torch::kFloat64);
  const GroundingLossConfig c;
  GroundingPrediction later = f.p;  // a later layer's copy is not counted
  later.selection_logits = torch::full({1, 5}, 3.0, torch::kFloat64);
  const GroundingLossTerms t = grounding_loss({f.p, later}, {f.t}, f.valid, c);
  // p = 0.5 at four negatives, 0.75 at the positive.
  const double bce = (4 * std::log(2.0) - std::log(0.75)) / 5;
  const double dice = 1 - (2 * 0.75 + 1) / (4 * 0.5 + 0.75 + 1 + 1);
  EXPECT_NEAR(t.selection_bce, bce, 1e-12);
  EXPECT_NEAR(t.selection_dice, dice, 1e-12);
  EXPECT_NEAR(t.total.item<double>() - none.total.item<double>(), c.selection_bce * bce + c.selection_dice * dice,
              1e-9);
}

TEST(GroundingLoss, PaddingPositionsDoNotCount) {
  LossFixture f;
  const GroundingLossTerms base = grounding_loss({f.p}, {f.t}, f.valid, GroundingLossConfig());
  f.p.token_logits[0][0][3] = 30.0;  // a confident logit at the padding position
  const GroundingLossTerms padded = grounding_loss({f.p}, {f.t}, f.valid, GroundingLossConfig());
  EXPECT_NEAR(padded.token, base.token, 1e-12);
}

}  // namespace
}  // namespace higs
