// Referring-expression config, text templates, parsing and generation
// (see synth_referring.h).
#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/base/error.h"
#include "core/base/stable_random.h"
#include "core/synth/referring.h"

namespace higs::synth {
namespace {

// Phrasing variants per relation: the words between target and anchor (or,
// for superlatives, the adjective). Longest first, so parsing tries " on top
// of " before " on ".
const std::map<std::string, std::vector<std::string>>& templates() {
  static const std::map<std::string, std::vector<std::string>> t = {
      {"closest", {" closest to ", " nearest to "}},
      {"farthest", {" farthest from ", " furthest from "}},
      {"next_to", {" next to ", " beside "}},
      {"on", {" on ", " on top of "}},
      {"under", {" under ", " below "}},
      {"left_of", {" to the left of ", " left of "}},
      {"right_of", {" to the right of ", " right of "}},
      {"between", {" between "}},
      {"biggest", {"biggest", "largest"}},
      {"smallest", {"smallest", "tiniest"}},
  };
  return t;
}

std::string spaced(std::string s) {
  std::replace(s.begin(), s.end(), '_', ' ');
  return s;
}

std::string name_text(const NounPhrase& n) {
  return (n.color.empty() ? "" : n.color + " ") + spaced(n.category);
}

// "the red trash can" -> {trash_can, red}, against the scene's names.
NounPhrase parse_name(const IndoorScene& scene, const std::string& text, const std::string& whole) {
  if (text.rfind("the ", 0) != 0) {
    throw Error("utterance '" + whole + "': expected 'the ...' at '" + text + "'");
  }
  std::string rest = text.substr(4);
  std::string joined = rest;
  std::replace(joined.begin(), joined.end(), ' ', '_');
  std::set<std::string> cats, colors;
  for (const auto& o : scene.objects) cats.insert(o.category), colors.insert(o.color);
  if (cats.count(joined)) return {joined, ""};
  const size_t sp = joined.find('_');
  if (sp != std::string::npos && colors.count(joined.substr(0, sp)) &&
      cats.count(joined.substr(sp + 1))) {
    return {joined.substr(sp + 1), joined.substr(0, sp)};
  }
  throw Error("utterance '" + whole + "': '" + rest + "' names no category of scene " +
              std::to_string(scene.seed));
}

uint64_t key_seed(uint64_t seed, uint64_t scene_seed, const std::string& relation, int target,
                  const std::vector<int>& anchors) {
  uint64_t h = hash_combine(hash_combine(seed, scene_seed), fnv1a_64(relation));
  h = hash_combine(h, static_cast<uint64_t>(target));
  for (int a : anchors) h = hash_combine(h, static_cast<uint64_t>(a));
  return h;
}

}  // namespace

ReferringConfig ReferringConfig::from_json(const Json& j, const std::string& path) {
  ReferringConfig c;
  ConfigReader r(j, path);
  r.get("seed", c.seed);
  r.get("next_to_max_gap_m", c.next_to_max_gap_m);
  r.get("next_to_margin_m", c.next_to_margin_m);
  r.get("extreme_margin_m", c.extreme_margin_m);
  r.get("contact_tol_m", c.contact_tol_m);
  r.get("side_min_offset_m", c.side_min_offset_m);
  r.get("side_margin_m", c.side_margin_m);
  r.get("side_max_distance_m", c.side_max_distance_m);
  r.get("between_max_offset_m", c.between_max_offset_m);
  r.get("between_inset_m", c.between_inset_m);
  r.get("between_margin_m", c.between_margin_m);
  r.get("size_margin_ratio", c.size_margin_ratio);
  r.get("min_distractors", c.min_distractors);
  r.get("max_per_relation", c.max_per_relation);
  r.get("use_colors", c.use_colors);
  r.get("train_percent", c.train_percent);
  r.get("val_percent", c.val_percent);
  r.get("relations", c.relations);
  r.get("oriented_categories", c.oriented_categories);
  r.finish();
  c.validate(path);
  return c;
}

Json ReferringConfig::to_json() const {
  return Json{{"seed", seed},
              {"next_to_max_gap_m", next_to_max_gap_m},
              {"next_to_margin_m", next_to_margin_m},
              {"extreme_margin_m", extreme_margin_m},
              {"contact_tol_m", contact_tol_m},
              {"side_min_offset_m", side_min_offset_m},
              {"side_margin_m", side_margin_m},
              {"side_max_distance_m", side_max_distance_m},
              {"between_max_offset_m", between_max_offset_m},
              {"between_inset_m", between_inset_m},
              {"between_margin_m", between_margin_m},
              {"size_margin_ratio", size_margin_ratio},
              {"min_distractors", min_distractors},
              {"max_per_relation", max_per_relation},
              {"use_colors", use_colors},
              {"train_percent", train_percent},
              {"val_percent", val_percent},
              {"relations", relations},
              {"oriented_categories", oriented_categories}};
}

void ReferringConfig::validate(const std::string& path) const {
  const auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  for (auto [k, v] : {std::pair<const char*, double>{"next_to_max_gap_m", next_to_max_gap_m},
                      {"next_to_margin_m", next_to_margin_m},
                      {"extreme_margin_m", extreme_margin_m},
                      {"contact_tol_m", contact_tol_m},
                      {"side_min_offset_m", side_min_offset_m},
                      {"side_margin_m", side_margin_m},
                      {"side_max_distance_m", side_max_distance_m},
                      {"between_max_offset_m", between_max_offset_m},
                      {"between_inset_m", between_inset_m},
                      {"between_margin_m", between_margin_m},
                      {"size_margin_ratio", size_margin_ratio}}) {
    config_require(v >= 0, key(k), "must be >= 0", v);
  }
  config_require(side_margin_m <= side_min_offset_m, key("side_margin_m"),
                 "must not exceed side_min_offset_m", side_margin_m);
  config_require(min_distractors >= 0, key("min_distractors"), "must be >= 0", min_distractors);
  config_require(max_per_relation >= 0, key("max_per_relation"), "must be >= 0", max_per_relation);
  config_require(train_percent >= 0 && val_percent >= 0 && train_percent + val_percent <= 100,
                 key("val_percent"), "train_percent + val_percent must be within [0, 100]",
                 val_percent);
  const auto& all = referring_relations();
  for (const auto& r : relations) {
    config_require(std::find(all.begin(), all.end(), r) != all.end(), key("relations"),
                   "unknown relation '" + r + "'", relations);
  }
}

std::string split_for_seed(uint64_t scene_seed, const ReferringConfig& c) {
  const uint64_t bucket = splitmix64(scene_seed ^ 0x53504C4954ull) % 100;  // "SPLIT"
  if (bucket < static_cast<uint64_t>(c.train_percent)) return "train";
  if (bucket < static_cast<uint64_t>(c.train_percent + c.val_percent)) return "val";
  return "test";
}

std::string render_text(const ReferringQuery& q, int variant) {
  const auto it = templates().find(q.relation);
  if (it == templates().end()) throw Error("referring expression: unknown relation '" + q.relation + "'");
  const std::string& words = it->second[static_cast<size_t>(variant) % it->second.size()];
  if (q.anchors.empty()) return "the " + words + " " + name_text(q.target);
  std::string text = "the " + name_text(q.target) + words + "the " + name_text(q.anchors[0]);
  if (q.anchors.size() == 2) text += " and the " + name_text(q.anchors[1]);
  return text;
}

ReferringQuery parse_utterance(const IndoorScene& scene, const Utterance& u) {
  const auto it = templates().find(u.relation);
  if (it == templates().end()) {
    throw Error("utterance '" + u.text + "': unknown relation '" + u.relation + "'");
  }
  ReferringQuery q;
  q.relation = u.relation;
  std::vector<std::string> words = it->second;
  std::sort(words.begin(), words.end(),
            [](const std::string& a, const std::string& b) { return a.size() > b.size(); });
  for (const std::string& w : words) {
    if (u.relation == "biggest" || u.relation == "smallest") {
      const std::string prefix = "the " + w + " ";
      if (u.text.rfind(prefix, 0) != 0) continue;
      q.target = parse_name(scene, "the " + u.text.substr(prefix.size()), u.text);
      return q;
    }
    const size_t pos = u.text.find(w);
    if (pos == std::string::npos) continue;
    q.target = parse_name(scene, u.text.substr(0, pos), u.text);
    const std::string rest = u.text.substr(pos + w.size());
    if (u.relation == "between") {
      const size_t andp = rest.find(" and the ");
      if (andp == std::string::npos) throw Error("utterance '" + u.text + "': expected '... and the ...'");
      q.anchors.push_back(parse_name(scene, rest.substr(0, andp), u.text));
      q.anchors.push_back(parse_name(scene, rest.substr(andp + 5), u.text));
    } else {
      q.anchors.push_back(parse_name(scene, rest, u.text));
    }
    return q;
  }
  throw Error("utterance '" + u.text + "': does not follow the templates of relation '" +
              u.relation + "'");
}

std::vector<Utterance> generate_utterances(const IndoorScene& scene, const ReferringConfig& c) {
  c.validate("referring");
  // Target names: category first, then category + colour, in object order.
  std::vector<NounPhrase> names;
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& o : scene.objects) {
    if (seen.insert({o.category, ""}).second) names.push_back({o.category, ""});
  }
  for (const auto& o : scene.objects) {
    if (c.use_colors && !o.color.empty() && seen.insert({o.category, o.color}).second) {
      names.push_back({o.category, o.color});
    }
  }
  // Anchors: objects with a unique name (category alone when possible).
  std::vector<std::pair<int, NounPhrase>> anchors;
  for (const auto& o : scene.objects) {
    if (objects_named(scene, {o.category, ""}).size() == 1) {
      anchors.push_back({o.instance_id, {o.category, ""}});
    } else if (!o.color.empty() && objects_named(scene, {o.category, o.color}).size() == 1) {
      anchors.push_back({o.instance_id, {o.category, o.color}});
    }
  }
  const std::string split = split_for_seed(scene.seed, c);
  std::vector<Utterance> out;
  for (const auto& rel : referring_relations()) {
    if (std::find(c.relations.begin(), c.relations.end(), rel) == c.relations.end()) continue;
    std::vector<ReferringQuery> queries;
    for (const auto& n : names) {
      if (rel == "biggest" || rel == "smallest") {
        queries.push_back({rel, n, {}});
        continue;
      }
      for (size_t i = 0; i < anchors.size(); ++i) {
        if (anchors[i].second.category == n.category) continue;
        if (rel != "between") {
          queries.push_back({rel, n, {anchors[i].second}});
          continue;
        }
        for (size_t j = i + 1; j < anchors.size(); ++j) {
          if (anchors[j].second.category != n.category) {
            queries.push_back({rel, n, {anchors[i].second, anchors[j].second}});
          }
        }
      }
    }
    std::vector<Utterance> found;
    std::set<std::pair<int, std::vector<int>>> emitted;
    for (const auto& q : queries) {
      const Resolution res = resolve(scene, q, c);
      if (!res.unambiguous(c.min_distractors)) continue;
      if (!emitted.insert({res.matches[0], res.anchor_ids}).second) continue;  // plain name won
      Utterance u;
      u.relation = rel;
      u.target_id = res.matches[0];
      u.anchor_ids = res.anchor_ids;
      u.split = split;
      StableRng rng(key_seed(c.seed, scene.seed, rel, u.target_id, u.anchor_ids));
      u.text = render_text(q, static_cast<int>(rng.uniform_index(2)));
      found.push_back(std::move(u));
    }
    if (c.max_per_relation > 0 && static_cast<int>(found.size()) > c.max_per_relation) {
      std::vector<size_t> idx(found.size());
      for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
      StableRng rng(key_seed(c.seed, scene.seed, rel, -1, {}));
      rng.shuffle(idx);
      idx.resize(static_cast<size_t>(c.max_per_relation));
      std::sort(idx.begin(), idx.end());
      std::vector<Utterance> kept;
      for (size_t i : idx) kept.push_back(found[i]);
      found.swap(kept);
    }
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

}  // namespace higs::synth
