// Similarity grounding with the relation measured on the boxes.
#include "models/grounding/relational_grounding.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"

namespace higs {
namespace {

BoxExtent box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return {Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1)};
}

TEST(RelationalGrounding, RelationFitMeasuresTheBoxes) {
  const RelationalGroundingConfig c;
  const BoxExtent table = box(0, 0, 0, 2, 1, 0.8);
  const BoxExtent near_chair = box(2.5, 0, 0, 3, 1, 0.8);  // centres 1.75 apart, 0.5 gap
  EXPECT_NEAR(relation_fit("closest", near_chair, {table}, c), -1.75, 1e-12);
  EXPECT_NEAR(relation_fit("farthest", near_chair, {table}, c), 1.75, 1e-12);
  EXPECT_NEAR(relation_fit("left_of", near_chair, {table}, c), -1.75, 1e-12);
  EXPECT_NEAR(relation_fit("next_to", near_chair, {table}, c), -0.5, 1e-12);
  EXPECT_NEAR(relation_fit("next_to", box(1, 0.5, 0.5, 3, 2, 2), {table}, c), 0.0, 1e-12);  // overlapping
  // A vase standing on the table (bottom 0.02 above its top, centre inside), and one beside it.
  EXPECT_NEAR(relation_fit("on", box(0.9, 0.4, 0.82, 1.1, 0.6, 1.1), {table}, c), -0.02, 1e-12);
  EXPECT_NEAR(relation_fit("on", box(2.9, 0.4, 0.8, 3.1, 0.6, 1.1), {table}, c), -1.0, 1e-12);
  // A box under the table; one as tall as the table beside it (centre 0.5 outside in x).
  EXPECT_NEAR(relation_fit("under", box(0.5, 0.2, 0, 1, 0.7, 0.4), {table}, c), 0.0, 1e-12);
  EXPECT_NEAR(relation_fit("under", box(2.25, 0.25, 0, 2.75, 0.75, 1.0), {table}, c), -(0.2 + 0.5), 1e-12);
  // Between anchors centred at x = 0 and x = 4 (y = 0.5): 0.25 off the segment, inside the insets.
  const BoxExtent right = box(3.5, 0, 0, 4.5, 1, 0.8), left = box(-0.5, 0, 0, 0.5, 1, 0.8);
  EXPECT_NEAR(relation_fit("between", box(1.5, 0.5, 0, 2.5, 1, 1), {left, right}, c), -0.25, 1e-12);
  // At x = 0.1 it is 0.2 short of the 0.3 inset.
  EXPECT_NEAR(relation_fit("between", box(0, 0, 0, 0.2, 1, 1), {left, right}, c), -0.2, 1e-12);
  EXPECT_NEAR(relation_fit("biggest", box(0, 0, 0, 2, 1, 0.5), {}, c), std::log(1.0), 1e-12);
  EXPECT_NEAR(relation_fit("smallest", box(0, 0, 0, 2, 1, 2), {}, c), -std::log(4.0), 1e-12);
  EXPECT_THROW(relation_fit("behind", near_chair, {table}, c), Error);
  EXPECT_THROW(relation_fit("closest", near_chair, {}, c), Error);
  EXPECT_THROW(relation_fit("between", near_chair, {table}, c), Error);
}

// A room of points on a 5 cm lattice: cubes of a given look.
struct Room {
  std::vector<float> xyz, feature;
  void cube(double x, double y, double z, double size, int look) {
    for (double a = 0; a <= size + 1e-9; a += 0.05) {
      for (double b = 0; b <= size + 1e-9; b += 0.05) {
        for (double c = 0; c <= size + 1e-9; c += 0.05) {
          xyz.insert(xyz.end(), {float(x + a), float(y + b), float(z + c)});
          for (int k = 0; k < 4; ++k) feature.push_back(k == look ? 1.f : 0.f);
        }
      }
    }
  }
  torch::Tensor points() const { return torch::tensor(xyz).view({-1, 3}); }
  torch::Tensor features() const { return torch::tensor(feature).view({-1, 4}); }
};

// Looks: 0 chair, 1 table, 2 sofa, 3 floor-ish background.
torch::Tensor embed(const std::string& phrase) {
  torch::Tensor t = torch::zeros({4});
  if (phrase.find("chair") != std::string::npos) t[0] = 1;
  if (phrase.find("table") != std::string::npos) t[1] = phrase.find("chair") != std::string::npos ? 0.5 : 1;
  if (phrase.find("sofa") != std::string::npos) t[2] = 1;
  if (t.sum().item<float>() == 0) throw Error("embed: no known word in '" + phrase + "'");
  return t;
}

TEST(RelationalGrounding, TheRelationChoosesAmongTheObjectsNamedLikeTheTarget) {
  Room r;
  r.cube(0, 2, 0, 0.4, 0);    // chair A, the biggest, far from the table
  r.cube(3, 1, 0, 0.3, 0);    // chair B, next to the table
  r.cube(1.6, 0, 0, 0.2, 0);  // chair C, on the line between sofa and table
  r.cube(3.5, 0, 0, 0.5, 1);  // table
  r.cube(-1.0, 0, 0, 0.5, 2); // sofa
  r.cube(0, 3.2, 0, 0.3, 3);  // something else
  const torch::Tensor points = r.points(), features = r.features();
  const FreeGroundingConfig grouping;
  const RelationalGroundingConfig config;
  const auto answer_x = [&](const std::string& text) {
    const RelationalGroundingResult g = ground_relational(points, features, text, embed, grouping, config);
    EXPECT_TRUE(g.applied) << text;
    EXPECT_EQ(g.boxes.size(), 3u) << text;  // the three chairs, and not the table
    EXPECT_EQ(g.fit.size(), g.boxes.size()) << text;
    return g.boxes.empty() ? -100.0 : g.boxes[0].min.x();
  };
  EXPECT_NEAR(answer_x("the chair closest to the table"), 3.0, 1e-6);
  EXPECT_NEAR(answer_x("the chair farthest from the table"), 0.0, 1e-6);
  EXPECT_NEAR(answer_x("the chair next to the table"), 3.0, 1e-6);
  EXPECT_NEAR(answer_x("the biggest chair"), 0.0, 1e-6);
  EXPECT_NEAR(answer_x("the smallest chair"), 1.6, 1e-6);
  EXPECT_NEAR(answer_x("the chair between the sofa and the table"), 1.6, 1e-6);
  const RelationalGroundingResult g =
      ground_relational(points, features, "the chair closest to the table", embed, grouping, config);
  ASSERT_EQ(g.anchors.size(), 1u);
  EXPECT_NEAR(g.anchors[0].min.x(), 3.5, 1e-6);
  EXPECT_EQ(g.query.relation, "closest");
  EXPECT_GE(g.fit[0], g.fit[1]);
  EXPECT_EQ(g.scores.size(0), points.size(0));
}

TEST(RelationalGrounding, WithoutARelationItIsSimilarityOfTheWholeText) {
  Room r;
  r.cube(0, 0, 0, 0.4, 0);
  r.cube(2, 0, 0, 0.4, 1);
  const torch::Tensor points = r.points(), features = r.features();
  const RelationalGroundingResult g = ground_relational(points, features, "the table", embed, {}, {});
  EXPECT_FALSE(g.applied);
  EXPECT_TRUE(g.fit.empty());
  const FreeGroundingResult s = ground_free(points, features, embed("the table"), {});
  ASSERT_EQ(g.boxes.size(), s.boxes.size());
  EXPECT_NEAR(g.boxes[0].min.x(), s.boxes[0].min.x(), 1e-9);
  EXPECT_NEAR(g.boxes[0].min.x(), 2.0, 1e-6);
  // Errors of the parse and of the embedder reach the caller.
  EXPECT_THROW(ground_relational(points, features, "the chair next to", embed, {}, {}), Error);
  EXPECT_THROW(ground_relational(points, features, "the lamp next to the table", embed, {}, {}), Error);
  RelationalGroundingConfig bad;
  bad.anchor_iou = 0;
  EXPECT_THROW(ground_relational(points, features, "the table", embed, {}, bad), Error);
}

}  // namespace
}  // namespace higs
