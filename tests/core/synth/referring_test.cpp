#include "core/synth/referring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "core/base/error.h"
#include "core/base/stable_random.h"
#include "support/test_util.h"

namespace higs::synth {
namespace {

SynthObject box_object(int id, const std::string& cat, const std::string& color,
                       Eigen::Vector3d lo, Eigen::Vector3d hi, double yaw = 0.0, int support = -1) {
  SynthObject o;
  o.instance_id = id;
  o.category = cat;
  o.color = color;
  o.aabb_min = lo;
  o.aabb_max = hi;
  o.yaw_rad = yaw;
  o.support_id = support;
  return o;
}

// A 6 m x 5 m room (see the expectations in the tests for the layout).
IndoorScene living_room() {
  IndoorScene s;
  s.seed = 1234;
  Room r;
  r.max = {6.0, 5.0};
  s.rooms = {r};
  s.objects = {
      box_object(0, "table", "brown", {2.2, 2.05, 0}, {3.8, 2.95, 0.75}),
      box_object(1, "chair", "red", {2.75, 1.35, 0}, {3.25, 1.85, 0.9}, M_PI / 2),
      box_object(2, "chair", "blue", {0.75, 3.95, 0}, {1.25, 4.45, 0.9}),
      box_object(3, "chair", "blue", {5.25, 0.35, 0}, {5.75, 0.85, 0.9}),
      box_object(4, "lamp", "white", {3.4, 2.3, 0.75}, {3.6, 2.5, 1.25}, 0.0, 0),
      box_object(5, "lamp", "yellow", {0.3, 0.3, 0}, {0.5, 0.5, 1.6}),
      box_object(6, "box", "green", {2.5, 2.3, 0}, {2.9, 2.7, 0.35}),
      box_object(7, "box", "green", {5.3, 4.3, 0}, {5.7, 4.7, 0.4}),
      box_object(8, "sofa", "gray", {2.0, 4.2, 0}, {4.0, 5.0, 0.85}, -M_PI / 2),
      box_object(9, "trash_can", "black", {3.25, 3.4, 0}, {3.55, 3.7, 0.5}),
      box_object(10, "trash_can", "black", {5.45, 2.35, 0}, {5.75, 2.65, 0.5}),
  };
  return s;
}

using Key = std::tuple<std::string, int, std::vector<int>>;

std::map<Key, Utterance> by_key(const std::vector<Utterance>& us) {
  std::map<Key, Utterance> m;
  for (const auto& u : us) m[{u.relation, u.target_id, u.anchor_ids}] = u;
  return m;
}

TEST(SynthReferring, EveryUtteranceIsUnambiguous) {
  const IndoorScene scene = living_room();
  const ReferringConfig cfg;
  const auto us = generate_utterances(scene, cfg);
  ASSERT_FALSE(us.empty());
  std::set<std::string> texts;
  for (const auto& u : us) {
    SCOPED_TRACE(u.text);
    EXPECT_TRUE(texts.insert(u.text).second) << "duplicate text";
    // Read the expression back from its words and evaluate it over all objects.
    const ReferringQuery q = parse_utterance(scene, u);
    EXPECT_TRUE(render_text(q, 0) == u.text || render_text(q, 1) == u.text);
    const Resolution res = resolve(scene, q, cfg);
    ASSERT_EQ(res.matches, std::vector<int>{u.target_id});
    EXPECT_TRUE(res.unclear.empty());
    EXPECT_EQ(res.anchor_ids, u.anchor_ids);
    EXPECT_GE(res.candidates, 2);  // same-name distractors exist
    EXPECT_GE(res.same_category, res.candidates);
    for (int a : u.anchor_ids) {
      EXPECT_NE(a, u.target_id);
    }
  }
}

TEST(SynthReferring, RelationsOnHandBuiltScene) {
  const IndoorScene scene = living_room();
  const auto m = by_key(generate_utterances(scene, ReferringConfig()));
  const auto has = [&](const std::string& rel, int target, std::vector<int> anchors) {
    return m.count({rel, target, anchors}) > 0;
  };
  EXPECT_TRUE(has("closest", 1, {0}));    // the chair closest to the table
  EXPECT_TRUE(has("farthest", 3, {0}));
  EXPECT_TRUE(has("next_to", 1, {0}));
  EXPECT_TRUE(has("on", 4, {0}));         // the lamp on the table
  EXPECT_TRUE(has("under", 6, {0}));      // the box under the table
  EXPECT_TRUE(has("left_of", 2, {8}));    // facing the sofa, chair 2 is on the left
  EXPECT_TRUE(has("right_of", 9, {8}));
  EXPECT_TRUE(has("between", 9, {0, 8}));
  EXPECT_TRUE(has("biggest", 5, {}));
  EXPECT_TRUE(has("smallest", 4, {}));
  // Colour only where the category is ambiguous: the blue chair nearest the table.
  ASSERT_TRUE(has("closest", 2, {0}));
  EXPECT_NE(m.at({"closest", 2, {0}}).text.find("blue chair"), std::string::npos);
  EXPECT_EQ(m.at({"next_to", 1, {0}}).text.find("red"), std::string::npos);
  // Anchors by category when unique, by colour + category when it repeats.
  EXPECT_NE(m.at({"on", 4, {0}}).text.find("the table"), std::string::npos);
  ASSERT_TRUE(has("closest", 6, {1}));  // the box closest to the red chair
  EXPECT_NE(m.at({"closest", 6, {1}}).text.find("the red chair"), std::string::npos);

  // Never: the only table has no distractor; boxes are too alike in size;
  // the table has no front, so no left/right of it.
  for (const auto& [k, u] : m) {
    EXPECT_NE(std::get<1>(k), 0) << u.text;
    EXPECT_FALSE(std::get<0>(k) == "biggest" && std::get<1>(k) >= 6 && std::get<1>(k) <= 7) << u.text;
    if (std::get<0>(k) == "left_of" || std::get<0>(k) == "right_of") {
      EXPECT_NE(std::get<2>(k)[0], 0) << u.text;
    }
  }
  std::set<std::string> rels;
  for (const auto& [k, u] : m) rels.insert(std::get<0>(k));
  EXPECT_EQ(rels.size(), referring_relations().size());
}

TEST(SynthReferring, BorderlineCasesAreRejected) {
  IndoorScene scene = living_room();
  const ReferringConfig cfg;
  // Two chairs almost equally far from the table: "farthest" is unclear.
  scene.objects[3].aabb_min = {5.05, 0.45, 0};
  scene.objects[3].aabb_max = {5.55, 0.95, 0.9};
  const Resolution far = resolve(scene, {"farthest", {"chair", ""}, {{"table", ""}}}, cfg);
  EXPECT_FALSE(far.unambiguous(cfg.min_distractors));
  EXPECT_FALSE(far.unclear.empty());
  // A non-unique anchor name resolves nothing.
  const Resolution amb = resolve(scene, {"next_to", {"table", ""}, {{"chair", ""}}}, cfg);
  EXPECT_FALSE(amb.anchors_unique);
  EXPECT_FALSE(amb.unambiguous(cfg.min_distractors));
  EXPECT_THROW(resolve(scene, {"inside", {"box", ""}, {}}, cfg), Error);
  EXPECT_THROW(resolve(scene, {"between", {"box", ""}, {{"table", ""}}}, cfg), Error);
}

// Random rooms: floor objects on a jittered grid (some facing random ways),
// small objects stacked on the supports, repeated categories and colours.
IndoorScene random_scene(uint64_t seed) {
  StableRng rng(seed);
  const std::vector<std::string> floor_cats = {"table", "chair", "sofa", "cabinet", "trash_can",
                                               "plant_pot", "box", "shelf"};
  const std::vector<std::string> small_cats = {"lamp", "monitor", "box", "vase"};
  const std::vector<std::string> colors = {"red", "blue", "white", "gray", "green"};
  IndoorScene s;
  s.seed = seed;
  int id = 0;
  for (int gx = 0; gx < 4; ++gx) {
    for (int gy = 0; gy < 4; ++gy) {
      if (rng.uniform() < 0.25) continue;
      const double sx = rng.uniform(0.3, 1.0), sy = rng.uniform(0.3, 1.0), sz = rng.uniform(0.3, 1.2);
      const double cx = 1.5 * gx + rng.uniform(-0.2, 0.2), cy = 1.5 * gy + rng.uniform(-0.2, 0.2);
      SynthObject o = box_object(id++, floor_cats[rng.uniform_index(floor_cats.size())],
                                 colors[rng.uniform_index(colors.size())],
                                 {cx - sx / 2, cy - sy / 2, 0}, {cx + sx / 2, cy + sy / 2, sz},
                                 rng.uniform(-M_PI, M_PI));
      s.objects.push_back(o);
      if (rng.uniform() < 0.4) {
        const double h = rng.uniform(0.1, 0.5);
        s.objects.push_back(box_object(id++, small_cats[rng.uniform_index(small_cats.size())],
                                       colors[rng.uniform_index(colors.size())],
                                       {cx - 0.1, cy - 0.1, sz}, {cx + 0.1, cy + 0.1, sz + h}, 0.0,
                                       o.instance_id));
      }
    }
  }
  return s;
}

TEST(SynthReferring, RandomScenesStayUnambiguous) {
  const ReferringConfig cfg;
  std::map<std::string, int> per_rel;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const IndoorScene scene = random_scene(seed);
    for (const auto& u : generate_utterances(scene, cfg)) {
      SCOPED_TRACE(u.text);
      ++per_rel[u.relation];
      const Resolution res = resolve(scene, parse_utterance(scene, u), cfg);
      EXPECT_TRUE(res.unambiguous(cfg.min_distractors));
      ASSERT_EQ(res.matches, std::vector<int>{u.target_id});
      EXPECT_EQ(res.anchor_ids, u.anchor_ids);
    }
  }
  for (const auto& rel : referring_relations()) EXPECT_GT(per_rel[rel], 0) << rel;
}

TEST(SynthReferring, DeterministicAndSplitBySeed) {
  const IndoorScene scene = living_room();
  ReferringConfig cfg;
  const auto a = generate_utterances(scene, cfg);
  const auto b = generate_utterances(scene, cfg);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].text, b[i].text);
    EXPECT_EQ(a[i].split, split_for_seed(scene.seed, cfg));
  }
  std::map<std::string, int> count;
  for (uint64_t seed = 0; seed < 2000; ++seed) ++count[split_for_seed(seed, cfg)];
  EXPECT_NEAR(count["train"], 1600, 80);
  EXPECT_NEAR(count["val"], 200, 50);
  EXPECT_NEAR(count["test"], 200, 50);
  EXPECT_EQ(split_for_seed(77, cfg), split_for_seed(77, ReferringConfig()));

  cfg.max_per_relation = 1;
  const auto sub = generate_utterances(scene, cfg);
  std::map<std::string, int> per_rel;
  for (const auto& u : sub) ++per_rel[u.relation];
  for (const auto& [rel, n] : per_rel) EXPECT_EQ(n, 1) << rel;
  EXPECT_EQ(per_rel.size(), referring_relations().size());
}

TEST(SynthReferring, JsonRoundTripAndErrors) {
  const IndoorScene scene = living_room();
  UtteranceSet set{scene.seed, generate_utterances(scene, ReferringConfig())};
  const std::string dir = test::temp_dir("referring");
  const std::string path = dir + "/utterances.json";
  write_utterances_json(path, set);
  const UtteranceSet back = read_utterances_json(path);
  EXPECT_EQ(back.scene_seed, set.scene_seed);
  ASSERT_EQ(back.utterances.size(), set.utterances.size());
  for (size_t i = 0; i < set.utterances.size(); ++i) {
    EXPECT_EQ(back.utterances[i].text, set.utterances[i].text);
    EXPECT_EQ(back.utterances[i].relation, set.utterances[i].relation);
    EXPECT_EQ(back.utterances[i].target_id, set.utterances[i].target_id);
    EXPECT_EQ(back.utterances[i].anchor_ids, set.utterances[i].anchor_ids);
    EXPECT_EQ(back.utterances[i].split, set.utterances[i].split);
  }
  const std::string bad = dir + "/bad.json";
  std::ofstream(bad) << R"({"format": "higs-utterances", "version": 1, "scene_seed": 3,
    "utterances": [{"text": "x", "relation": "near", "target_id": 1, "anchor_ids": [], "split": "train"}]})";
  try {
    read_utterances_json(bad);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("utterances[0].relation"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_utterances_json(dir + "/missing.json"), Error);
}

TEST(SynthReferring, ConfigRoundTrip) {
  ReferringConfig c;
  c.relations = {"on", "under"};
  EXPECT_EQ(ReferringConfig::from_json(c.to_json(), "referring").to_json(), c.to_json());
  EXPECT_THROW(ReferringConfig::from_json(Json{{"relations", {"inside"}}}, "referring"), Error);
  EXPECT_THROW(ReferringConfig::from_json(Json{{"next_to_gap", 1.0}}, "referring"), Error);
}

}  // namespace
}  // namespace higs::synth
