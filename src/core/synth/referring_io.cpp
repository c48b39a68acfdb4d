// utterances.json reading and writing (format in synth_referring.h).
#include <algorithm>
#include <set>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/synth/referring.h"

namespace higs::synth {
namespace {

constexpr const char* kFormat = "higs-utterances";
constexpr int kVersion = 1;

[[noreturn]] void fail(const std::string& path, const std::string& where, const std::string& msg) {
  throw Error("utterances file '" + path + "': " + where + ": " + msg);
}

const Json& member(const Json& obj, const char* key, const std::string& path,
                   const std::string& where) {
  const auto it = obj.find(key);
  if (it == obj.end()) fail(path, where, std::string("missing key '") + key + "'");
  return *it;
}

}  // namespace

void write_utterances_json(const std::string& path, const UtteranceSet& set) {
  // Ordered keys keep the file in the documented, readable order.
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& u : set.utterances) {
    list.push_back(nlohmann::ordered_json{{"text", u.text},
                        {"relation", u.relation},
                        {"target_id", u.target_id},
                        {"anchor_ids", u.anchor_ids},
                        {"split", u.split}});
  }
  const nlohmann::ordered_json doc{{"format", kFormat},
                 {"version", kVersion},
                 {"scene_seed", set.scene_seed},
                 {"utterances", list}};
  write_file_atomic(path, doc.dump(1) + "\n");
}

UtteranceSet read_utterances_json(const std::string& path) {
  Json doc;
  try {
    doc = Json::parse(read_file(path));
  } catch (const Json::parse_error& e) {
    fail(path, "parse", e.what());
  }
  if (!doc.is_object()) fail(path, "document", "expected an object");
  const Json& format = member(doc, "format", path, "document");
  if (format != kFormat) fail(path, "format", "expected \"" + std::string(kFormat) + "\", got " + format.dump());
  const Json& version = member(doc, "version", path, "document");
  if (version != kVersion) fail(path, "version", "unsupported version " + version.dump());
  const Json& seed = member(doc, "scene_seed", path, "document");
  if (!seed.is_number_unsigned()) fail(path, "scene_seed", "expected a non-negative integer, got " + seed.dump());
  const Json& list = member(doc, "utterances", path, "document");
  if (!list.is_array()) fail(path, "utterances", "expected an array");

  UtteranceSet set;
  set.scene_seed = seed.get<uint64_t>();
  const auto& rels = referring_relations();
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "utterances[" + std::to_string(i) + "]";
    const Json& e = list[i];
    if (!e.is_object()) fail(path, where, "expected an object");
    Utterance u;
    const Json& text = member(e, "text", path, where);
    const Json& relation = member(e, "relation", path, where);
    const Json& target = member(e, "target_id", path, where);
    const Json& anchors = member(e, "anchor_ids", path, where);
    const Json& split = member(e, "split", path, where);
    if (!text.is_string()) fail(path, where + ".text", "expected a string");
    if (!relation.is_string() ||
        std::find(rels.begin(), rels.end(), relation.get<std::string>()) == rels.end()) {
      fail(path, where + ".relation", "unknown relation " + relation.dump());
    }
    if (!target.is_number_integer() || target.get<int64_t>() < 0) {
      fail(path, where + ".target_id", "expected a non-negative integer, got " + target.dump());
    }
    if (!anchors.is_array()) fail(path, where + ".anchor_ids", "expected an array");
    for (const auto& a : anchors) {
      if (!a.is_number_integer() || a.get<int64_t>() < 0) {
        fail(path, where + ".anchor_ids", "expected non-negative integers, got " + a.dump());
      }
      u.anchor_ids.push_back(a.get<int>());
    }
    if (!split.is_string() || (split != "train" && split != "val" && split != "test")) {
      fail(path, where + ".split", "expected \"train\", \"val\" or \"test\", got " + split.dump());
    }
    u.text = text.get<std::string>();
    u.relation = relation.get<std::string>();
    u.target_id = target.get<int>();
    u.split = split.get<std::string>();
    set.utterances.push_back(std::move(u));
  }
  const std::set<std::string> known = {"format", "version", "scene_seed", "utterances"};
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (!known.count(it.key())) fail(path, "document", "unknown key '" + it.key() + "'");
  }
  return set;
}

}  // namespace higs::synth
