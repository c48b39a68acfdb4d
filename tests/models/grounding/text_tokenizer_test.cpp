// Word tokens: compounds, unknown words, the empty-vocabulary error, the
// vocabulary file round trip and the target-word rule.
#include "models/grounding/text_tokenizer.h"

#include <gtest/gtest.h>

#include "core/base/error.h"

namespace higs {
namespace {

TEST(TextTokenizer, JoinsCompoundsAndLowerCases) {
  const TextVocabulary v({}, {"trash_can", "coffee_table"});
  const auto words = v.tokenize_words("The red Trash can, next to the coffee  table!");
  const std::vector<std::string> expected{"the", "red", "trash_can", "next", "to", "the", "coffee_table"};
  EXPECT_EQ(words, expected);
}

TEST(TextTokenizer, UnknownWordsMapToTheUnknownToken) {
  const TextVocabulary v = TextVocabulary::from_texts({"the red chair", "the table"}, {});
  const auto ids = v.encode("the purple chair", 10);
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_EQ(ids[0], v.id("the"));
  EXPECT_EQ(ids[1], TextVocabulary::kUnknown);
  EXPECT_EQ(ids[2], v.id("chair"));
  EXPECT_NE(ids[2], TextVocabulary::kUnknown);
  EXPECT_EQ(v.encode("the red chair next to the table", 4).size(), 4u);  // truncated
}

TEST(TextTokenizer, QueryWithoutKnownWordsIsAnError) {
  const TextVocabulary v = TextVocabulary::from_texts({"the red chair"}, {});
  try {
    v.encode_known("zebra giraffe", 10);
    FAIL() << "accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("zebra giraffe"), std::string::npos) << m;
    EXPECT_NE(m.find("vocabulary"), std::string::npos) << m;
  }
  EXPECT_THROW(v.encode_known("", 10), Error);
}

TEST(TextTokenizer, VocabularyRoundTripsThroughJson) {
  const TextVocabulary v = TextVocabulary::from_texts({"the red trash can", "a box"}, {"trash_can"});
  const TextVocabulary w = TextVocabulary::from_json(v.to_json(), "vocab");
  EXPECT_EQ(w.words(), v.words());
  EXPECT_EQ(w.id("trash_can"), v.id("trash_can"));
  EXPECT_EQ(w.compounds(), v.compounds());
  Json bad = v.to_json();
  bad["words"].push_back("red");
  EXPECT_THROW(TextVocabulary::from_json(bad, "vocab"), Error);
  EXPECT_THROW(TextVocabulary::from_json(Json::array(), "vocab"), Error);
}

TEST(TextTokenizer, TargetWordsAreTheFirstContentRun) {
  const TextVocabulary v({}, {"trash_can"});
  const auto at = [&](const std::string& s) { return target_word_positions(v.tokenize_words(s)); };
  EXPECT_EQ(at("the red chair next to the table"), (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(at("the biggest blue trash can"), (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(at("the lamp between the bed and the desk"), (std::vector<int64_t>{1}));
  EXPECT_EQ(at("the chair to the left of the sofa"), (std::vector<int64_t>{1}));
  EXPECT_TRUE(at("the next to").empty());
}

}  // namespace
}  // namespace higs
