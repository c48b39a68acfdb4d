// Embedding table and object / background features (see synth_semantics.h).
#include "core/synth/semantics.h"

#include <cmath>
#include <unordered_map>

#include "core/base/error.h"
#include "core/base/stable_random.h"

namespace higs::synth {
namespace {

struct CategorySpec {
  const char* word;
  const char* group;
  const char* subgroup;
};

// The documented vocabulary (header comment); extend through add_category().
const CategorySpec kCategories[] = {
    {"table", "furniture", "surface"},      {"desk", "furniture", "surface"},
    {"coffee_table", "furniture", "surface"}, {"nightstand", "furniture", "surface"},
    {"counter", "furniture", "surface"},    {"chair", "furniture", "seat"},
    {"sofa", "furniture", "seat"},          {"armchair", "furniture", "seat"},
    {"stool", "furniture", "seat"},         {"bench", "furniture", "seat"},
    {"bed", "furniture", "bed"},            {"shelf", "furniture", "storage"},
    {"bookshelf", "furniture", "storage"},  {"cabinet", "furniture", "storage"},
    {"wardrobe", "furniture", "storage"},   {"dresser", "furniture", "storage"},
    {"monitor", "electronics", "screen"},   {"tv", "electronics", "screen"},
    {"laptop", "electronics", "computer"},  {"keyboard", "electronics", "computer"},
    {"lamp", "electronics", "lighting"},    {"box", "container", "box"},
    {"trash_can", "container", "bin"},      {"basket", "container", "bin"},
    {"plant_pot", "container", "pot"},      {"vase", "container", "pot"},
    {"plant", "decor", "plant"},            {"pillow", "decor", "soft"},
    {"rug", "decor", "soft"},               {"picture", "decor", "wall"},
    {"mirror", "decor", "wall"},            {"ball", "decor", "toy"},
    {"wall", "structure", "vertical"},
    {"door", "structure", "vertical"},      {"window", "structure", "vertical"},
    {"floor", "structure", "horizontal"},   {"ceiling", "structure", "horizontal"},
};

const std::pair<const char*, const char*> kColors[] = {
    {"red", "warm"},    {"orange", "warm"}, {"yellow", "warm"},   {"pink", "warm"},
    {"brown", "warm"},  {"green", "cool"},  {"blue", "cool"},     {"purple", "cool"},
    {"cyan", "cool"},   {"teal", "cool"},   {"white", "neutral"}, {"black", "neutral"}, {"gray", "neutral"},
    {"beige", "neutral"},
};

// Synonyms a user may type; they map onto the vocabulary word.
const std::unordered_map<std::string, std::string>& aliases() {
  static const std::unordered_map<std::string, std::string> m = {
      {"grey", "gray"},         {"couch", "sofa"},      {"bookcase", "bookshelf"},
      {"television", "tv"},     {"garbage_can", "trash_can"}, {"trash_bin", "trash_can"},
      {"flower_pot", "plant_pot"}, {"cupboard", "cabinet"},
  };
  return m;
}

std::string canonical(const std::string& w) {
  const auto it = aliases().find(w);
  return it == aliases().end() ? w : it->second;
}

torch::Tensor to_tensor(const Eigen::VectorXd& v) {
  auto t = torch::empty({static_cast<int64_t>(v.size())}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (Eigen::Index i = 0; i < v.size(); ++i) p[i] = static_cast<float>(v[i]);
  return t;
}

Eigen::VectorXd normalised(const Eigen::VectorXd& v) {
  const double n = v.norm();
  return n > 0 ? Eigen::VectorXd(v / n) : v;
}

}  // namespace

SemanticConfig SemanticConfig::from_json(const Json& j, const std::string& path) {
  SemanticConfig c;
  ConfigReader r(j, path);
  r.get("seed", c.seed);
  r.get("dim", c.dim);
  r.get("category_weight", c.category_weight);
  r.get("color_weight", c.color_weight);
  r.get("group_weight", c.group_weight);
  r.get("subgroup_weight", c.subgroup_weight);
  r.get("color_group_weight", c.color_group_weight);
  r.get("anchor_weight", c.anchor_weight);
  r.get("object_noise_std", c.object_noise_std);
  r.get("frame_noise_std", c.frame_noise_std);
  r.finish();
  c.validate(path);
  return c;
}

Json SemanticConfig::to_json() const {
  return Json{{"seed", seed},
              {"dim", dim},
              {"category_weight", category_weight},
              {"color_weight", color_weight},
              {"group_weight", group_weight},
              {"subgroup_weight", subgroup_weight},
              {"color_group_weight", color_group_weight},
              {"anchor_weight", anchor_weight},
              {"object_noise_std", object_noise_std},
              {"frame_noise_std", frame_noise_std}};
}

void SemanticConfig::validate(const std::string& path) const {
  const auto key = [&](const char* k) { return path.empty() ? std::string(k) : path + "." + k; };
  config_require(dim > 0, key("dim"), "must be positive", dim);
  config_require(category_weight > 0, key("category_weight"), "must be positive", category_weight);
  config_require(color_weight >= 0, key("color_weight"), "must be >= 0", color_weight);
  config_require(group_weight >= 0, key("group_weight"), "must be >= 0", group_weight);
  config_require(subgroup_weight >= 0, key("subgroup_weight"), "must be >= 0", subgroup_weight);
  config_require(group_weight * group_weight + subgroup_weight * subgroup_weight < 1.0,
                 key("subgroup_weight"), "group_weight^2 + subgroup_weight^2 must be < 1",
                 subgroup_weight);
  config_require(color_group_weight >= 0 && color_group_weight < 1, key("color_group_weight"),
                 "must be in [0, 1)", color_group_weight);
  config_require(anchor_weight >= 0, key("anchor_weight"), "must be >= 0", anchor_weight);
  config_require(object_noise_std >= 0, key("object_noise_std"), "must be >= 0", object_noise_std);
  config_require(frame_noise_std >= 0, key("frame_noise_std"), "must be >= 0", frame_noise_std);
}

SemanticTable::SemanticTable(const SemanticConfig& config) : config_(config) {
  config_.validate("semantics");
  for (const auto& c : kCategories) category_groups_[c.word] = {c.group, c.subgroup};
  for (const auto& c : kColors) color_groups_[c.first] = c.second;
}

void SemanticTable::add_category(const std::string& word, const std::string& group,
                                 const std::string& subgroup) {
  category_groups_[word] = {group, subgroup};
}

void SemanticTable::add_color(const std::string& word, const std::string& group) {
  color_groups_[word] = group;
}

bool SemanticTable::is_category(const std::string& word) const {
  return category_groups_.count(canonical(word)) > 0;
}

bool SemanticTable::is_color(const std::string& word) const {
  return color_groups_.count(canonical(word)) > 0;
}

std::vector<std::string> SemanticTable::categories() const {
  std::vector<std::string> out;
  for (const auto& kv : category_groups_) out.push_back(kv.first);
  return out;
}

std::vector<std::string> SemanticTable::colors() const {
  std::vector<std::string> out;
  for (const auto& kv : color_groups_) out.push_back(kv.first);
  return out;
}

// A random unit vector seeded by the table seed and the key's FNV-1a hash:
// the same key gives the same vector on every machine.
Eigen::VectorXd SemanticTable::word_vector(const std::string& key) const {
  StableRng rng(hash_combine(config_.seed, fnv1a_64(key)));
  Eigen::VectorXd v(config_.dim);
  for (int64_t i = 0; i < config_.dim; ++i) v[i] = rng.normal();
  return normalised(v);
}

Eigen::VectorXd SemanticTable::category_vector(const std::string& word) const {
  const std::string w = canonical(word);
  const auto it = category_groups_.find(w);
  if (it == category_groups_.end()) return word_vector("category:" + w);
  const double a = config_.group_weight, b = config_.subgroup_weight;
  const double c = std::sqrt(1.0 - a * a - b * b);
  const auto& [group, subgroup] = it->second;
  return normalised(a * word_vector("group:" + group) +
                    b * word_vector("subgroup:" + group + "/" + subgroup) +
                    c * word_vector("category:" + w));
}

Eigen::VectorXd SemanticTable::color_vector(const std::string& word) const {
  const std::string w = canonical(word);
  const auto it = color_groups_.find(w);
  if (it == color_groups_.end()) return word_vector("color:" + w);
  const double a = config_.color_group_weight;
  return normalised(a * word_vector("color_group:" + it->second) +
                    std::sqrt(1.0 - a * a) * word_vector("color:" + w));
}

Eigen::VectorXd SemanticTable::mix(const std::string& category, const std::string& color) const {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(config_.dim);
  if (!category.empty()) v += config_.category_weight * category_vector(category);
  if (!color.empty()) v += config_.color_weight * color_vector(color);
  return normalised(v);
}

// Isotropic noise with E|n|^2 = noise_std^2: per-component std noise_std/sqrt(D).
Eigen::VectorXd SemanticTable::noise(uint64_t seed, double noise_std) const {
  Eigen::VectorXd n = Eigen::VectorXd::Zero(config_.dim);
  if (noise_std <= 0) return n;
  StableRng rng(seed);
  const double s = noise_std / std::sqrt(static_cast<double>(config_.dim));
  for (int64_t i = 0; i < config_.dim; ++i) n[i] = s * rng.normal();
  return n;
}

torch::Tensor SemanticTable::category_embedding(const std::string& word) const {
  return to_tensor(category_vector(word));
}

torch::Tensor SemanticTable::color_embedding(const std::string& word) const {
  return to_tensor(color_vector(word));
}

namespace {
const char* background_word(BackgroundId id) {
  switch (id) {
    case kWall: return "wall";
    case kFloor: return "floor";
    case kCeiling: return "ceiling";
    default: break;
  }
  throw Error("background feature: id " + std::to_string(static_cast<int>(id)) +
              " is not a background class (wall -2, floor -3, ceiling -4)");
}
}  // namespace

torch::Tensor SemanticTable::background_embedding(BackgroundId id) const {
  return to_tensor(category_vector(background_word(id)));
}

torch::Tensor SemanticTable::clean_object_feature(const std::string& category,
                                                  const std::string& color) const {
  return to_tensor(mix(category, color));
}

torch::Tensor SemanticTable::object_feature(const SynthObject& obj, uint64_t noise_seed,
                                            double noise_std) const {
  return to_tensor(normalised(mix(obj.category, obj.color) + noise(noise_seed, noise_std)));
}

torch::Tensor SemanticTable::background_feature(BackgroundId id, uint64_t noise_seed,
                                                double noise_std) const {
  return to_tensor(
      normalised(category_vector(background_word(id)) + noise(noise_seed, noise_std)));
}

torch::Tensor SemanticTable::instance_feature(const IndoorScene& scene, int id,
                                              int64_t frame_index) const {
  Eigen::VectorXd clean;
  if (id >= 0) {
    const SynthObject* obj = nullptr;
    for (const auto& o : scene.objects) {
      if (o.instance_id == id) obj = &o;
    }
    if (!obj) throw Error("instance feature: no object with id " + std::to_string(id));
    clean = mix(obj->category, obj->color);
  } else {
    clean = category_vector(background_word(static_cast<BackgroundId>(id)));
  }
  const uint64_t object_seed = hash_combine(hash_combine(scene.seed, 0x0B1Eu), id);
  const uint64_t frame_seed = hash_combine(object_seed, static_cast<uint64_t>(frame_index));
  return to_tensor(normalised(clean + noise(object_seed, config_.object_noise_std) +
                              noise(frame_seed, config_.frame_noise_std)));
}

}  // namespace higs::synth
