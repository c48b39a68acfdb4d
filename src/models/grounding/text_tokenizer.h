// Word tokens of a grounding query. No CLIP tokenizer can run here, so a
// query is split into words: lower-cased, every character that is not a
// letter, digit or '_' read as a space, and runs of words that form one of
// the vocabulary's compound names ("trash can" -> trash_can, "coffee table"
// -> coffee_table) joined into one token, longest first. The vocabulary is
// built from the training utterances; index 0 is padding, 1 the unknown
// word. Queries are padded or truncated to max_length tokens.
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/base/config.h"

namespace higs {

// Positions of the words that name the query's target: the first run of
// words that are neither determiners nor words of a spatial relation or a
// superlative ("the biggest red chair next to the table" -> "red chair").
// This is how the templates of the referring expressions are built (the
// target first, then the relation and its anchors) and how most
// descriptions read. words: tokenize_words output. Empty when every word is
// a function word.
std::vector<int64_t> target_word_positions(const std::vector<std::string>& words);

class TextVocabulary {
 public:
  static constexpr int64_t kPad = 0;
  static constexpr int64_t kUnknown = 1;

  TextVocabulary() = default;
  // words: the known words (duplicates and the reserved names ignored);
  // compounds: names written with '_' that the tokenizer joins.
  TextVocabulary(const std::vector<std::string>& words, const std::set<std::string>& compounds);

  // Every distinct word of `texts` (after tokenize_words with `compounds`).
  static TextVocabulary from_texts(const std::vector<std::string>& texts, const std::set<std::string>& compounds);

  // Lower-cased words with compounds joined (no ids yet).
  std::vector<std::string> tokenize_words(const std::string& text) const;
  // Token ids, one per word (unknown words -> kUnknown), at most max_length.
  std::vector<int64_t> encode(const std::string& text, int64_t max_length) const;
  // encode(), refusing a query none of whose words is known (higs::Error
  // naming the query).
  std::vector<int64_t> encode_known(const std::string& text, int64_t max_length) const;

  int64_t size() const { return int64_t(words_.size()); }
  int64_t id(const std::string& word) const;  // kUnknown when absent
  const std::string& word(int64_t id) const;  // throws for ids out of range
  const std::vector<std::string>& words() const { return words_; }
  const std::set<std::string>& compounds() const { return compounds_; }

  // {"words": [...], "compounds": [...]}; from_json checks the reserved
  // entries and duplicates (higs::Error naming `path`).
  Json to_json() const;
  static TextVocabulary from_json(const Json& j, const std::string& path);

 private:
  std::vector<std::string> words_{"<pad>", "<unk>"};
  std::map<std::string, int64_t> ids_{{"<pad>", kPad}, {"<unk>", kUnknown}};
  std::set<std::string> compounds_;
  size_t longest_compound_ = 1;  // in words
};

}  // namespace higs
