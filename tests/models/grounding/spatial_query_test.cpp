// Reading target, relation and anchors from a query's words.
#include "models/grounding/spatial_query.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/synth/referring.h"

namespace higs {
namespace {

TEST(SpatialQuery, EveryTemplateOfTheReferringGeneratorReadsBack) {
  for (const std::string& relation : synth::referring_relations()) {
    synth::ReferringQuery q;
    q.relation = relation;
    q.target = {"trash_can", "red"};
    if (relation == "between") {
      q.anchors = {{"sofa", ""}, {"table", "blue"}};
    } else if (relation != "biggest" && relation != "smallest") {
      q.anchors = {{"coffee_table", "white"}};
    }
    for (int variant = 0; variant < 2; ++variant) {
      const std::string text = synth::render_text(q, variant);
      const SpatialQuery s = parse_spatial_query(text);
      EXPECT_EQ(s.relation, relation) << text;
      EXPECT_EQ(s.target, "the red trash can") << text;
      ASSERT_EQ(s.anchors.size(), q.anchors.size()) << text;
      if (relation == "between") {
        EXPECT_EQ(s.anchors[0], "the sofa") << text;
        EXPECT_EQ(s.anchors[1], "the blue table") << text;
      } else if (!q.anchors.empty()) {
        EXPECT_EQ(s.anchors[0], "the white coffee table") << text;
      }
    }
  }
}

TEST(SpatialQuery, TheFirstAndLongestPhraseDecides) {
  SpatialQuery s = parse_spatial_query("The lamp ON the left of the bed, near the door");
  EXPECT_EQ(s.relation, "left_of");
  EXPECT_EQ(s.relation_words, "on the left of");
  EXPECT_EQ(s.target, "the lamp");
  ASSERT_EQ(s.anchors.size(), 1u);
  EXPECT_EQ(s.anchors[0], "the bed near the door");  // only the first relation is read
  s = parse_spatial_query("the vase on top of the shelf");
  EXPECT_EQ(s.relation, "on");
  EXPECT_EQ(s.anchors[0], "the shelf");
  s = parse_spatial_query("the red chair");
  EXPECT_EQ(s.relation, "");
  EXPECT_EQ(s.target, "the red chair");
  EXPECT_TRUE(s.anchors.empty());
  s = parse_spatial_query("green box, the largest");
  EXPECT_EQ(s.relation, "biggest");
  EXPECT_EQ(s.target, "green box the");
}

TEST(SpatialQuery, MissingPartsAreErrorsThatSaySo) {
  const auto message = [](const std::string& text) {
    try {
      parse_spatial_query(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("the chair next to").find("no anchor words after 'next to'"), std::string::npos);
  EXPECT_NE(message("next to the table").find("no target words"), std::string::npos);
  EXPECT_NE(message("the box between the sofa").find("two anchors"), std::string::npos);
  EXPECT_NE(message("the box between the sofa and").find("two anchors"), std::string::npos);
  EXPECT_NE(message("the biggest").find("No target words"), std::string::npos);
  EXPECT_NE(message(" ,. ").find("has no word"), std::string::npos);
}

}  // namespace
}  // namespace higs
