#include "models/grounding/text_tokenizer.h"

#include <algorithm>
#include <cctype>

#include "core/base/error.h"

namespace higs {
namespace {

std::vector<std::string> split_lower_words(const std::string& text) {
  std::vector<std::string> words;
  std::string cur;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c) || c == '_') {
      cur.push_back(static_cast<char>(std::tolower(c)));
    } else if (!cur.empty()) {
      words.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) words.push_back(cur);
  return words;
}

// Determiners, relation and superlative words of the referring templates
// (core/synth/referring.h) and of common descriptions.
const std::set<std::string>& function_words() {
  static const std::set<std::string> words{
      "the", "a", "an", "this", "that", "closest", "nearest", "farthest", "furthest", "to", "from",
      "next", "beside", "near", "on", "top", "of", "under", "below", "beneath", "above", "left", "right",
      "between", "and", "biggest", "largest", "smallest", "tiniest", "is", "in", "at", "with", "behind",
      "front", "which", "that's", "one"};
  return words;
}

size_t compound_length(const std::string& name) { return size_t(std::count(name.begin(), name.end(), '_')) + 1; }

}  // namespace

std::vector<int64_t> target_word_positions(const std::vector<std::string>& words) {
  std::vector<int64_t> out;
  for (size_t i = 0; i < words.size(); ++i) {
    const bool content = function_words().count(words[i]) == 0;
    if (content) {
      out.push_back(int64_t(i));
    } else if (!out.empty()) {
      break;
    }
  }
  return out;
}

TextVocabulary::TextVocabulary(const std::vector<std::string>& words, const std::set<std::string>& compounds)
    : compounds_(compounds) {
  for (const auto& c : compounds_) longest_compound_ = std::max(longest_compound_, compound_length(c));
  for (const auto& w : words) {
    if (w.empty() || ids_.count(w)) continue;
    ids_.emplace(w, int64_t(words_.size()));
    words_.push_back(w);
  }
}

TextVocabulary TextVocabulary::from_texts(const std::vector<std::string>& texts,
                                          const std::set<std::string>& compounds) {
  const TextVocabulary splitter({}, compounds);
  std::set<std::string> seen;
  for (const auto& t : texts)
    for (const auto& w : splitter.tokenize_words(t)) seen.insert(w);
  return TextVocabulary(std::vector<std::string>(seen.begin(), seen.end()), compounds);
}

std::vector<std::string> TextVocabulary::tokenize_words(const std::string& text) const {
  const std::vector<std::string> words = split_lower_words(text);
  std::vector<std::string> out;
  for (size_t i = 0; i < words.size();) {
    size_t taken = 1;
    for (size_t n = std::min(longest_compound_, words.size() - i); n >= 2; --n) {
      std::string joined = words[i];
      for (size_t k = 1; k < n; ++k) joined += "_" + words[i + k];
      if (compounds_.count(joined)) {
        out.push_back(joined);
        taken = n;
        break;
      }
    }
    if (taken == 1) out.push_back(words[i]);
    i += taken;
  }
  return out;
}

int64_t TextVocabulary::id(const std::string& word) const {
  const auto it = ids_.find(word);
  return it == ids_.end() ? kUnknown : it->second;
}

const std::string& TextVocabulary::word(int64_t id) const {
  if (id < 0 || id >= size()) throw Error("TextVocabulary: token id " + std::to_string(id) + " out of range");
  return words_[size_t(id)];
}

std::vector<int64_t> TextVocabulary::encode(const std::string& text, int64_t max_length) const {
  std::vector<int64_t> ids;
  for (const auto& w : tokenize_words(text)) {
    if (int64_t(ids.size()) >= max_length) break;
    ids.push_back(id(w));
  }
  return ids;
}

std::vector<int64_t> TextVocabulary::encode_known(const std::string& text, int64_t max_length) const {
  std::vector<int64_t> ids = encode(text, max_length);
  if (std::none_of(ids.begin(), ids.end(), [](int64_t i) { return i != kUnknown; })) {
    throw Error("query '" + text + "': none of its words is in the grounding model's vocabulary of " +
                std::to_string(size() - 2) + " words");
  }
  return ids;
}

Json TextVocabulary::to_json() const {
  return {{"words", std::vector<std::string>(words_.begin() + 2, words_.end())},
          {"compounds", std::vector<std::string>(compounds_.begin(), compounds_.end())}};
}

TextVocabulary TextVocabulary::from_json(const Json& j, const std::string& path) {
  if (!j.is_object() || !j.contains("words") || !j["words"].is_array() || !j.contains("compounds") ||
      !j["compounds"].is_array()) {
    throw Error(path + ": vocabulary must be an object with arrays 'words' and 'compounds'");
  }
  std::vector<std::string> words;
  std::set<std::string> seen{"<pad>", "<unk>"};
  for (const auto& w : j["words"]) {
    if (!w.is_string() || w.get<std::string>().empty()) throw Error(path + ": vocabulary words must be non-empty strings");
    if (!seen.insert(w.get<std::string>()).second) {
      throw Error(path + ": vocabulary word '" + w.get<std::string>() + "' is reserved or appears twice");
    }
    words.push_back(w.get<std::string>());
  }
  std::set<std::string> compounds;
  for (const auto& c : j["compounds"]) {
    if (!c.is_string()) throw Error(path + ": vocabulary compounds must be strings");
    compounds.insert(c.get<std::string>());
  }
  return TextVocabulary(words, compounds);
}

}  // namespace higs
