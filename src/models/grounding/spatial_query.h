// A grounding query read as target, spatial relation and anchors: "the
// chair closest to the red table" -> target "chair", relation "closest",
// anchor "red table". The relation words are the Sr3D vocabulary (the
// relations of core/synth/referring.h, the paper's Sec. 4.3 benchmark):
//   closest   closest to, nearest to, closest, nearest
//   farthest  farthest from, furthest from, farthest, furthest
//   next_to   next to, beside, near, by
//   on        on top of, on, atop
//   under     under, below, beneath, underneath
//   left_of   to the left of, on the left of, left of
//   right_of  to the right of, on the right of, right of
//   between   between {A1} and {A2}
//   biggest   biggest, largest;  smallest  smallest, tiniest
// The first relation phrase of the text (the longest at its position)
// splits it: the words before are the target, the words after the anchor
// (for "between", the anchors either side of the first "and"); biggest and
// smallest take no anchor and the target is the rest of the text. A text
// with no relation phrase is all target. Words are lower-cased runs of
// letters and digits; the phrases keep them joined by single spaces, for
// the text encoder to embed.
#pragma once
#include <string>
#include <vector>

namespace higs {

struct SpatialQuery {
  std::string relation;              // "" when the text names none
  std::string target;                // e.g. "the red chair"
  std::vector<std::string> anchors;  // 0 (none, biggest, smallest), 1, or 2 (between)
  std::string relation_words;        // the phrase that named the relation, e.g. "closest to"
};

// Throws higs::Error naming the text when it has no word, when a relation
// lacks its anchor(s) ("the chair next to"), when "between" has no "and"
// between two non-empty anchors, or when the target is empty ("next to the
// table").
SpatialQuery parse_spatial_query(const std::string& text);

// The relations parse_spatial_query can return, besides "".
const std::vector<std::string>& spatial_relations();

}  // namespace higs
