// The front of an anchor box from the surface around it, and left / right
// measured with it.
#include "models/grounding/anchor_front.h"

#include <gtest/gtest.h>

#include "models/grounding/relational_grounding.h"

namespace higs {
namespace {

// Points on a 5 cm lattice filling axis-aligned blocks, each with a look
// (a one-hot 3-d feature: 0 chair, 1 sofa, 2 background).
struct Blocks {
  std::vector<float> xyz, feature;
  void block(double x0, double y0, double z0, double x1, double y1, double z1, int look = 2) {
    for (double x = x0; x <= x1 + 1e-9; x += 0.05) {
      for (double y = y0; y <= y1 + 1e-9; y += 0.05) {
        for (double z = z0; z <= z1 + 1e-9; z += 0.05) {
          xyz.insert(xyz.end(), {float(x), float(y), float(z)});
          for (int k = 0; k < 3; ++k) feature.push_back(k == look ? 1.f : 0.f);
        }
      }
    }
  }
  torch::Tensor points() const { return torch::tensor(xyz).view({-1, 3}); }
  torch::Tensor features() const { return torch::tensor(feature).view({-1, 3}); }
};

BoxExtent extent(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1), Eigen::Vector2d::Zero()};
}

void expect_front(const Eigen::Vector2d& f, double x, double y) {
  EXPECT_NEAR(f.x(), x, 1e-6) << f.transpose();
  EXPECT_NEAR(f.y(), y, 1e-6) << f.transpose();
}

TEST(AnchorFront, AChairFacesAwayFromItsBackrest) {
  Blocks b;
  b.block(0, 0, 0.40, 0.5, 0.5, 0.45);   // seat
  b.block(0, 0, 0.45, 0.05, 0.5, 0.9);   // backrest at -x
  expect_front(anchor_front(b.points(), extent(0, 0, 0, 0.5, 0.5, 0.9)), 1, 0);
  Blocks turned;
  turned.block(0, 0, 0.40, 0.5, 0.5, 0.45);
  turned.block(0, 0.45, 0.45, 0.5, 0.5, 0.9);  // backrest at +y
  expect_front(anchor_front(turned.points(), extent(0, 0, 0, 0.5, 0.5, 0.9)), 0, -1);
}

TEST(AnchorFront, AFlatTopIsTurnedByTheWallBehindItOrNotAtAll) {
  Blocks cabinet;
  cabinet.block(0, 0, 0, 0.6, 0.4, 0.8);  // no top cue: the top is centred
  const BoxExtent box = extent(0, 0, 0, 0.6, 0.4, 0.8);
  EXPECT_EQ(anchor_front(cabinet.points(), box), Eigen::Vector2d::Zero());
  cabinet.block(-1, 0.45, 0, 2, 0.45, 2.0);  // a wall 5 cm behind the +y face
  expect_front(anchor_front(cabinet.points(), box), 0, -1);
  EXPECT_EQ(anchor_front(torch::zeros({0, 3}), box), Eigen::Vector2d::Zero());
}

TEST(AnchorFront, LeftAndRightAreSeenFacingTheAnchor) {
  const RelationalGroundingConfig c;
  BoxExtent sofa = extent(0, 0, 0, 1, 1, 1);
  sofa.front = Eigen::Vector2d(1, 0);  // faces +x: its right, seen facing it, is +y
  const BoxExtent at_plus_y = extent(0, 1, 0, 1, 2, 1), at_minus_y = extent(0, -1, 0, 1, 0, 1);
  // Centres 1 m apart, 1 m to the side: min(1, 0.3) - 0.1 * 1.
  EXPECT_NEAR(relation_fit("right_of", at_plus_y, {sofa}, c), 0.2, 1e-12);
  EXPECT_NEAR(relation_fit("left_of", at_plus_y, {sofa}, c), -1.1, 1e-12);
  EXPECT_NEAR(relation_fit("left_of", at_minus_y, {sofa}, c), 0.2, 1e-12);
  sofa.front = Eigen::Vector2d::Zero();  // unknown: nearest
  EXPECT_NEAR(relation_fit("left_of", at_plus_y, {sofa}, c), -1.0, 1e-12);
}

TEST(AnchorFront, GroundingPicksTheChairOnTheNamedSide) {
  // A sofa facing +x (back at low x) with a chair on each side; the chair
  // at -y is the nearer one, so "nearest" alone would pick it for both.
  Blocks room;
  room.block(2, 2, 0, 3, 3.5, 0.4, 1);      // seat
  room.block(2, 2, 0.4, 2.2, 3.5, 0.9, 1);  // back
  room.block(2.2, 1.3, 0, 2.6, 1.7, 0.8, 0);  // chair at -y (sofa's left, seen facing it)
  room.block(2.2, 4.0, 0, 2.6, 4.4, 0.8, 0);  // chair at +y (its right)
  room.block(0, 0, -0.05, 6, 6, -0.05, 2);    // floor
  const torch::Tensor f = room.features();
  const TextEmbedder embed = [](const std::string& phrase) {
    torch::Tensor t = torch::zeros({3});
    if (phrase.find("chair") != std::string::npos) t[0] = 1;
    if (phrase.find("sofa") != std::string::npos) t[1] = 1;
    return t;
  };
  FreeGroundingConfig grouping;
  for (const auto& [text, y] : {std::pair<std::string, double>{"the chair to the right of the sofa", 4.2},
                                {"the chair left of the sofa", 1.5}}) {
    const RelationalGroundingResult r = ground_relational(room.points(), f, text, embed, grouping, {});
    ASSERT_TRUE(r.applied) << text;
    ASSERT_FALSE(r.boxes.empty()) << text;
    EXPECT_NEAR(0.5 * (r.boxes[0].min.y() + r.boxes[0].max.y()), y, 0.1) << text;
    EXPECT_NEAR(r.anchor_front.x(), 1.0, 1e-6) << text;
  }
  RelationalGroundingConfig no_front;
  no_front.orient_anchors = false;  // nearest: the -y chair both times
  const RelationalGroundingResult r =
      ground_relational(room.points(), f, "the chair to the right of the sofa", embed, grouping, no_front);
  EXPECT_NEAR(0.5 * (r.boxes[0].min.y() + r.boxes[0].max.y()), 1.5, 0.1);
}

}  // namespace
}  // namespace higs
