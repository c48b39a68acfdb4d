#include "core/synth/semantics.h"

#include <gtest/gtest.h>

#include "core/base/error.h"

namespace higs::synth {
namespace {

float cosine(const torch::Tensor& a, const torch::Tensor& b) {
  return (a * b).sum().item<float>() / (a.norm().item<float>() * b.norm().item<float>());
}

SynthObject make_object(int id, const std::string& category, const std::string& color) {
  SynthObject o;
  o.instance_id = id;
  o.category = category;
  o.color = color;
  return o;
}

TEST(SynthSemantics, EmbeddingsAreUnitNormAndDeterministic) {
  const SemanticTable a, b;
  for (const std::string w : {"table", "chair", "plant_pot", "unheard_of_gadget"}) {
    const auto ea = a.category_embedding(w);
    ASSERT_EQ(ea.sizes(), (std::vector<int64_t>{768}));
    EXPECT_NEAR(ea.norm().item<float>(), 1.0f, 1e-5f) << w;
    EXPECT_TRUE(torch::equal(ea, b.category_embedding(w))) << w;
  }
  for (const std::string c : {"red", "gray", "magenta"}) {
    EXPECT_NEAR(a.color_embedding(c).norm().item<float>(), 1.0f, 1e-5f);
    EXPECT_TRUE(torch::equal(a.color_embedding(c), b.color_embedding(c)));
  }
  EXPECT_TRUE(torch::equal(a.color_embedding("grey"), a.color_embedding("gray")));
  const auto f1 = a.object_feature(make_object(0, "chair", "red"), 7, 0.3);
  EXPECT_NEAR(f1.norm().item<float>(), 1.0f, 1e-5f);
  EXPECT_TRUE(torch::equal(f1, b.object_feature(make_object(0, "chair", "red"), 7, 0.3)));
  EXPECT_FALSE(torch::equal(f1, a.object_feature(make_object(0, "chair", "red"), 8, 0.3)));

  SemanticConfig other;
  other.seed = 99;
  EXPECT_LT(cosine(SemanticTable(other).category_embedding("chair"), a.category_embedding("chair")),
            0.2f);
}

TEST(SynthSemantics, CategoryCorrelationFollowsGroups) {
  const SemanticTable t;
  const auto desk = t.category_embedding("desk");
  const float same_sub = cosine(desk, t.category_embedding("table"));
  const float same_group = cosine(desk, t.category_embedding("chair"));
  const float other_group = cosine(desk, t.category_embedding("plant_pot"));
  EXPECT_GT(same_sub, same_group);
  EXPECT_GT(same_group, other_group);
  EXPECT_NEAR(same_sub, 0.35 * 0.35 + 0.45 * 0.45, 0.12);
  EXPECT_NEAR(other_group, 0.0, 0.12);
}

TEST(SynthSemantics, TextRedChairFindsRedChair) {
  const SemanticTable t;
  const std::vector<SynthObject> objs = {
      make_object(0, "chair", "blue"), make_object(1, "chair", "red"),
      make_object(2, "sofa", "red"),   make_object(3, "table", "brown"),
      make_object(4, "box", "red"),    make_object(5, "chair", "green")};
  for (const std::string q : {"red chair", "the red chair", "Red_Chairs", "the chair that is red",
                               "the red chair next to the table"}) {
    const auto text = t.text_embedding(q);
    EXPECT_NEAR(text.norm().item<float>(), 1.0f, 1e-5f);
    int best = -1;
    float best_cos = -2.0f;
    for (const auto& o : objs) {
      const float c = cosine(text, t.object_feature(o, 100 + o.instance_id, 0.2));
      if (c > best_cos) best_cos = c, best = o.instance_id;
    }
    EXPECT_EQ(best, 1) << q;
  }
  // The phrase without anchors equals the clean object feature.
  EXPECT_LT((t.text_embedding("red chair") - t.clean_object_feature("chair", "red")).abs().max().item<float>(), 1e-6f);
}

TEST(SynthSemantics, TokenizerFindsPhrases) {
  const SemanticTable t;
  const auto p = t.parse_phrases("The blue trash cans left of the white shelves, between boxes");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0], std::make_pair(std::string("trash_can"), std::string("blue")));
  EXPECT_EQ(p[1], std::make_pair(std::string("shelf"), std::string("white")));
  EXPECT_EQ(p[2], std::make_pair(std::string("box"), std::string()));
  EXPECT_THROW(t.text_embedding("the one on the left"), Error);
}

TEST(SynthSemantics, FrameFeaturesFollowMasks) {
  const SemanticTable t;
  IndoorScene scene;
  scene.seed = 5;
  scene.objects = {make_object(3, "lamp", "yellow"), make_object(8, "desk", "brown")};
  auto ids = torch::full({4, 5}, static_cast<int>(kWall), torch::kInt32);
  ids.index_put_({0}, static_cast<int>(kCeiling));
  ids.index_put_({3}, static_cast<int>(kFloor));
  ids.index_put_({1, 1}, 8);
  ids.index_put_({1, 2}, 8);
  ids.index_put_({2, 3}, 3);
  ids.index_put_({2, 4}, static_cast<int>(kNoHit));
  const FrameSemantics fs = frame_semantics(t, scene, ids, 2, "test");
  EXPECT_EQ(fs.row_ids, (std::vector<int>{kCeiling, kFloor, kWall, 3, 8}));
  ASSERT_EQ(fs.instance_features.sizes(), (std::vector<int64_t>{5, 768}));
  EXPECT_EQ(fs.instance[1][1].item<int>(), 4);
  EXPECT_EQ(fs.instance[2][3].item<int>(), 3);
  EXPECT_EQ(fs.instance[0][0].item<int>(), 0);
  EXPECT_EQ(fs.instance[2][4].item<int>(), -1);
  EXPECT_NEAR(fs.instance_features.norm(2, 1).min().item<float>(), 1.0f, 1e-5f);
  // Same id, other frame: close (shared object-level draw) but not equal.
  const auto desk_f2 = fs.instance_features[4];
  const auto desk_f9 = t.instance_feature(scene, 8, 9);
  EXPECT_FALSE(torch::equal(desk_f2, desk_f9));
  EXPECT_GT(cosine(desk_f2, desk_f9), 0.95f);
  EXPECT_GT(cosine(desk_f2, t.text_embedding("desk")), 0.9f);
  EXPECT_TRUE(torch::equal(fs.instance_features, frame_semantics(t, scene, ids, 2).instance_features));

  ids.index_put_({0, 0}, 42);
  EXPECT_THROW(frame_semantics(t, scene, ids, 2, "frame_000002.png"), Error);
}

TEST(SynthSemantics, ConfigRoundTripAndValidation) {
  SemanticConfig c;
  c.anchor_weight = 0.5;
  const auto back = SemanticConfig::from_json(c.to_json(), "semantics");
  EXPECT_EQ(back.to_json(), c.to_json());
  EXPECT_THROW(SemanticConfig::from_json(Json{{"dim", 0}}, "semantics"), Error);
  EXPECT_THROW(SemanticConfig::from_json(Json{{"bogus", 1}}, "semantics"), Error);
}

}  // namespace
}  // namespace higs::synth
