// Reading a query's relation words (spatial_query.h).
#include "models/grounding/spatial_query.h"

#include <cctype>
#include <sstream>

#include "core/base/error.h"

namespace higs {
namespace {

struct RelationPhrase {
  std::vector<std::string> words;
  std::string relation;
};

// Longest first at a position: "on the left of" before "on".
const std::vector<RelationPhrase>& relation_phrases() {
  static const std::vector<RelationPhrase> p = {
      {{"to", "the", "left", "of"}, "left_of"},   {{"on", "the", "left", "of"}, "left_of"},
      {{"to", "the", "right", "of"}, "right_of"}, {{"on", "the", "right", "of"}, "right_of"},
      {{"on", "top", "of"}, "on"},                {{"closest", "to"}, "closest"},
      {{"nearest", "to"}, "closest"},             {{"farthest", "from"}, "farthest"},
      {{"furthest", "from"}, "farthest"},         {{"next", "to"}, "next_to"},
      {{"left", "of"}, "left_of"},                {{"right", "of"}, "right_of"},
      {{"closest"}, "closest"},                   {{"nearest"}, "closest"},
      {{"farthest"}, "farthest"},                 {{"furthest"}, "farthest"},
      {{"beside"}, "next_to"},                    {{"near"}, "next_to"},
      {{"by"}, "next_to"},                        {{"on"}, "on"},
      {{"atop"}, "on"},                           {{"under"}, "under"},
      {{"below"}, "under"},                       {{"beneath"}, "under"},
      {{"underneath"}, "under"},                  {{"between"}, "between"},
      {{"biggest"}, "biggest"},                   {{"largest"}, "biggest"},
      {{"smallest"}, "smallest"},                 {{"tiniest"}, "smallest"},
  };
  return p;
}

std::vector<std::string> lower_words(const std::string& text) {
  std::string clean;
  clean.reserve(text.size());
  for (unsigned char c : text) clean.push_back(std::isalnum(c) ? char(std::tolower(c)) : ' ');
  std::istringstream in(clean);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string joined(const std::vector<std::string>& w, size_t begin, size_t end) {
  std::string s;
  for (size_t i = begin; i < end; ++i) s += (s.empty() ? "" : " ") + w[i];
  return s;
}

// Only articles: "the" alone names nothing.
bool names_nothing(const std::vector<std::string>& w, size_t begin, size_t end) {
  for (size_t i = begin; i < end; ++i) {
    if (w[i] != "the" && w[i] != "a" && w[i] != "an") return false;
  }
  return true;
}

}  // namespace

const std::vector<std::string>& spatial_relations() {
  static const std::vector<std::string> r = {"closest", "farthest", "next_to", "on",      "under",
                                             "left_of", "right_of", "between", "biggest", "smallest"};
  return r;
}

SpatialQuery parse_spatial_query(const std::string& text) {
  const std::vector<std::string> w = lower_words(text);
  if (w.empty()) throw Error("spatial query: '" + text + "' has no word");
  SpatialQuery q;
  size_t at = w.size(), length = 0;
  for (size_t i = 0; i < w.size() && at == w.size(); ++i) {
    for (const RelationPhrase& p : relation_phrases()) {
      if (i + p.words.size() > w.size()) continue;
      bool match = true;
      for (size_t k = 0; k < p.words.size() && match; ++k) match = w[i + k] == p.words[k];
      if (match) {  // the list is longest first at any position
        at = i;
        length = p.words.size();
        q.relation = p.relation;
        break;
      }
    }
  }
  if (q.relation.empty()) {
    q.target = joined(w, 0, w.size());
    return q;
  }
  q.relation_words = joined(w, at, at + length);
  const size_t after = at + length;
  const auto fail = [&](const std::string& why) {
    return Error("spatial query: '" + text + "': " + why);
  };
  if (q.relation == "biggest" || q.relation == "smallest") {
    std::vector<std::string> rest(w.begin(), w.begin() + long(at));
    rest.insert(rest.end(), w.begin() + long(after), w.end());
    if (names_nothing(rest, 0, rest.size())) throw fail("'" + q.relation_words + "' of what? No target words");
    q.target = joined(rest, 0, rest.size());
    return q;
  }
  if (names_nothing(w, 0, at)) throw fail("no target words before '" + q.relation_words + "'");
  q.target = joined(w, 0, at);
  if (q.relation == "between") {
    size_t split = w.size();
    for (size_t i = after; i < w.size(); ++i) {
      if (w[i] == "and") {
        split = i;
        break;
      }
    }
    if (split == w.size() || names_nothing(w, after, split) || names_nothing(w, split + 1, w.size())) {
      throw fail("'between' needs two anchors, 'between the A and the B'");
    }
    q.anchors = {joined(w, after, split), joined(w, split + 1, w.size())};
    return q;
  }
  if (names_nothing(w, after, w.size())) throw fail("no anchor words after '" + q.relation_words + "'");
  q.anchors = {joined(w, after, w.size())};
  return q;
}

}  // namespace higs
