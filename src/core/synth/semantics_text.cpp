// Text side of the simulated vision-language space: a tiny tokenizer that
// turns a query into noun phrases and embeds them like objects, and the
// per-frame mask-feature builder (see synth_semantics.h).
#include <algorithm>
#include <cctype>
#include <set>
#include <sstream>
#include <unordered_set>

#include "core/base/error.h"
#include "core/synth/semantics.h"
#include "core/base/tensor_check.h"

namespace higs::synth {
namespace {

// Articles, fillers and the spatial words of the referring templates: they
// carry no appearance, so the sentence embedding ignores them (a CLIP text
// feature of "the chair left of the desk" is dominated by the nouns too).
const std::unordered_set<std::string>& skipped_words() {
  static const std::unordered_set<std::string> s = {
      "the", "a", "an", "this", "that", "these", "those", "is", "are", "was", "it",
      "its", "one", "ones", "which", "who", "with", "in", "at", "of", "to", "from",
      "and", "or", "by", "for", "as", "be", "there", "here", "please", "find", "show",
      "me", "where", "located", "placed", "standing", "sitting", "lying", "object",
      "thing", "near", "nearest", "closest", "close", "far", "farthest", "furthest",
      "next", "beside", "besides", "on", "onto", "top", "under", "below", "beneath",
      "underneath", "above", "over", "left", "right", "between", "biggest", "largest",
      "smallest", "tiniest", "big", "large", "small", "little", "tall", "tallest",
      "short", "front", "behind", "back", "facing", "side", "when", "you", "look",
  };
  return s;
}

// English plural endings, enough for furniture nouns (boxes, shelves, benches).
std::string singular(const std::string& w) {
  const auto ends = [&](const char* suf) {
    const size_t n = std::char_traits<char>::length(suf);
    return w.size() > n + 1 && w.compare(w.size() - n, n, suf) == 0;
  };
  if (ends("ies")) return w.substr(0, w.size() - 3) + "y";
  if (ends("lves")) return w.substr(0, w.size() - 3) + "f";
  if (ends("xes") || ends("ches") || ends("shes") || ends("sses")) return w.substr(0, w.size() - 2);
  if (ends("s") && !ends("ss") && !ends("us") && !ends("is")) return w.substr(0, w.size() - 1);
  return w;
}

std::vector<std::string> words_of(const std::string& text) {
  std::string clean;
  clean.reserve(text.size());
  for (unsigned char c : text) clean.push_back(std::isalnum(c) ? std::tolower(c) : ' ');
  std::istringstream in(clean);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (const auto& p : parts) s += (s.empty() ? "" : "_") + p;
  return s;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> SemanticTable::parse_phrases(
    const std::string& phrase) const {
  std::vector<std::pair<std::string, std::string>> out;
  std::vector<std::string> nouns;
  std::string pending_color;
  const auto flush = [&]() {
    if (nouns.empty()) return;
    out.emplace_back(join(nouns), pending_color);
    nouns.clear();
    pending_color.clear();
  };
  for (const std::string& raw : words_of(phrase)) {
    if (skipped_words().count(raw)) {
      flush();
      continue;
    }
    const bool known = is_category(raw) || is_color(raw);
    const std::string w = known ? raw : singular(raw);
    if (is_color(w)) {
      flush();
      if (pending_color.empty()) pending_color = w;
    } else {
      nouns.push_back(w);
    }
  }
  flush();
  if (!pending_color.empty()) {  // "the chair that is red"
    if (!out.empty() && out.back().second.empty()) {
      out.back().second = pending_color;
    } else {
      out.emplace_back("", pending_color);
    }
  }
  return out;
}

torch::Tensor SemanticTable::text_embedding(const std::string& phrase) const {
  const auto phrases = parse_phrases(phrase);
  if (phrases.empty()) {
    throw Error("text embedding: no category or colour word in '" + phrase + "'");
  }
  Eigen::VectorXd v = Eigen::VectorXd::Zero(config_.dim);
  for (size_t k = 0; k < phrases.size(); ++k) {
    const double w = k == 0 ? 1.0 : config_.anchor_weight;
    v += w * mix(phrases[k].first, phrases[k].second);
  }
  const double n = v.norm();
  auto t = torch::empty({config_.dim}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (int64_t i = 0; i < config_.dim; ++i) p[i] = static_cast<float>(v[i] / n);
  return t;
}

FrameSemantics frame_semantics(const SemanticTable& table, const IndoorScene& scene,
                               const torch::Tensor& id_image, int64_t frame_index,
                               const std::string& source) {
  check_tensor(id_image, "id_image", {-1, -1}, torch::kInt32);
  const auto ids = id_image.contiguous();
  const int32_t* src = ids.data_ptr<int32_t>();
  const int64_t n = ids.numel();

  // Ids are small integers: mark the present ones in a dense table over
  // [min_id, max_id] rather than a per-pixel set insertion.
  int lo = 0, hi = -1;
  for (int64_t i = 0; i < n; ++i) {
    if (src[i] == kNoHit) continue;
    if (hi < lo) lo = hi = src[i];
    lo = std::min(lo, src[i]);
    hi = std::max(hi, src[i]);
  }
  std::set<int> object_ids;
  for (const auto& o : scene.objects) object_ids.insert(o.instance_id);
  const auto bad_id = [&](int id) {
    return Error("frame semantics" + (source.empty() ? std::string() : " (" + source + ")") +
                 ": frame " + std::to_string(frame_index) + " has id " + std::to_string(id) +
                 " that is neither an object of scene " + std::to_string(scene.seed) +
                 " nor a background class");
  };
  if (hi >= lo && lo < kCeiling) throw bad_id(lo);
  if (hi >= lo && hi >= 0 && (object_ids.empty() || hi > *object_ids.rbegin())) throw bad_id(hi);
  std::vector<int32_t> row_of(hi >= lo ? static_cast<size_t>(hi - lo + 1) : 0, -1);
  for (int64_t i = 0; i < n; ++i) {
    if (src[i] != kNoHit) row_of[src[i] - lo] = 0;
  }
  FrameSemantics out;
  for (size_t k = 0; k < row_of.size(); ++k) {
    if (row_of[k] < 0) continue;
    const int id = lo + static_cast<int>(k);
    const bool ok = id >= 0 ? object_ids.count(id) > 0 : (id == kWall || id == kFloor || id == kCeiling);
    if (!ok) throw bad_id(id);
    row_of[k] = static_cast<int32_t>(out.row_ids.size());
    out.row_ids.push_back(id);
  }

  out.instance = torch::empty_like(ids);
  int32_t* dst = out.instance.data_ptr<int32_t>();
  for (int64_t i = 0; i < n; ++i) dst[i] = src[i] == kNoHit ? -1 : row_of[src[i] - lo];

  out.instance_features = torch::empty({static_cast<int64_t>(out.row_ids.size()), table.dim()},
                                       torch::kFloat32);
  for (size_t k = 0; k < out.row_ids.size(); ++k) {
    out.instance_features[static_cast<int64_t>(k)] =
        table.instance_feature(scene, out.row_ids[k], frame_index);
  }
  return out;
}

}  // namespace higs::synth
