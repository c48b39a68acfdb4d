// Box parameterisation and overlap measures against hand-computed values.
#include "models/grounding/box_ops.h"

#include <gtest/gtest.h>

namespace higs {
namespace {

TEST(BoxOps, CentreSizeRoundTrip) {
  torch::manual_seed(1);
  const torch::Tensor lo = torch::rand({20, 3}, torch::kFloat64) * 4 - 2;
  const torch::Tensor boxes = torch::cat({lo, lo + 0.05 + torch::rand({20, 3}, torch::kFloat64) * 3}, 1);
  auto [centre, size_raw] = centre_size_from_boxes(boxes);
  EXPECT_TRUE(torch::allclose(boxes_from_centre_size(centre, size_raw), boxes, 1e-9, 1e-9));
  // Sizes are positive for any raw value.
  const torch::Tensor any = boxes_from_centre_size(torch::zeros({5, 3}), torch::randn({5, 3}) * 20);
  EXPECT_TRUE((any.slice(1, 3, 6) - any.slice(1, 0, 3)).gt(0).all().item<bool>());
}

TEST(BoxOps, IouAndGiouOfHandMadeBoxes) {
  const torch::Tensor a = torch::tensor({{0., 0., 0., 2., 2., 2.}}, torch::kFloat64);
  const torch::Tensor b = torch::tensor({{1., 1., 1., 3., 3., 3.},    // overlap 1, union 15
                                         {0., 0., 0., 2., 2., 2.},    // equal
                                         {3., 0., 0., 4., 1., 1.}},   // disjoint
                                        torch::kFloat64);
  const torch::Tensor iou = box_iou_pairwise(a, b), giou = box_giou_pairwise(a, b);
  EXPECT_NEAR(iou[0][0].item<double>(), 1.0 / 15.0, 1e-12);
  // Enclosing box of the first pair: [0,3]^3 = 27: GIoU = 1/15 - (27 - 15)/27.
  EXPECT_NEAR(giou[0][0].item<double>(), 1.0 / 15.0 - 12.0 / 27.0, 1e-12);
  EXPECT_NEAR(iou[0][1].item<double>(), 1.0, 1e-12);
  EXPECT_NEAR(giou[0][1].item<double>(), 1.0, 1e-12);
  // Disjoint: union 8 + 1 = 9, enclosing [0,4]x[0,2]x[0,2] = 16: GIoU = -(16 - 9)/16.
  EXPECT_NEAR(iou[0][2].item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(giou[0][2].item<double>(), -7.0 / 16.0, 1e-12);
  EXPECT_NEAR(box_l1_pairwise(a, b)[0][0].item<double>(), 6.0, 1e-12);
  EXPECT_NEAR(box_volume(b)[2].item<double>(), 1.0, 1e-12);
}

TEST(BoxOps, GiouGradientMatchesFiniteDifferences) {
  torch::manual_seed(2);
  const torch::Tensor a = torch::tensor({{0.1, 0.2, 0.0, 1.3, 1.1, 0.9}}, torch::kFloat64).requires_grad_(true);
  const torch::Tensor b = torch::tensor({{0.5, 0.4, 0.3, 1.9, 1.5, 1.2}}, torch::kFloat64);
  const torch::Tensor g = torch::autograd::grad({box_giou_pairwise(a, b).sum()}, {a})[0];
  for (int k = 0; k < 6; ++k) {
    torch::NoGradGuard no_grad;
    const double h = 1e-6;
    torch::Tensor ap = a.detach().clone(), am = a.detach().clone();
    ap[0][k] += h;
    am[0][k] -= h;
    const double fd = (box_giou_pairwise(ap, b).item<double>() - box_giou_pairwise(am, b).item<double>()) / (2 * h);
    EXPECT_NEAR(g[0][k].item<double>(), fd, 1e-6) << "coordinate " << k;
  }
}

}  // namespace
}  // namespace higs
