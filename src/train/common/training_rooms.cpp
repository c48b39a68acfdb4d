#include "train/common/training_rooms.h"

#include <set>

#include "core/base/error.h"
#include "core/base/progress.h"

namespace higs {

void TrainingRoomsConfig::read(ConfigReader& r) {
  r.get("train_seeds", train_seeds);
  r.get("first_seed", first_seed);
  r.get("num_scenes", num_scenes);
  r.get("frames_per_scene", frames_per_scene);
  r.get("width", width);
  r.get("height", height);
  r.section("synth", synth);
}

void TrainingRoomsConfig::write(Json& j) const {
  Json seeds = Json::array();
  for (auto s : train_seeds) seeds.push_back(s);
  j["train_seeds"] = seeds;
  j["first_seed"] = first_seed;
  j["num_scenes"] = num_scenes;
  j["frames_per_scene"] = frames_per_scene;
  j["width"] = width;
  j["height"] = height;
  j["synth"] = synth.to_json();
}

std::vector<uint64_t> TrainingRoomsConfig::seeds() const {
  if (!train_seeds.empty()) return train_seeds;
  std::vector<uint64_t> s;
  for (int i = 0; i < num_scenes; ++i) s.push_back(first_seed + uint64_t(i));
  return s;
}

SynthDatasetConfig TrainingRoomsConfig::room_config(uint64_t seed, bool features) const {
  SynthDatasetConfig sc = synth;
  sc.seed = seed;
  sc.frames = frames_per_scene;
  sc.features = features;
  sc.utterances = false;
  sc.render.width = width;
  sc.render.height = height;
  return sc;
}

Json TrainingRoomsConfig::seeds_json() const {
  Json a = Json::array();
  for (auto x : seeds()) a.push_back(x);
  return a;
}

void TrainingRoomsConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(num_scenes > 0, p + "num_scenes", "must be > 0", num_scenes);
  const auto s = seeds();
  config_require(std::set<uint64_t>(s.begin(), s.end()).size() == s.size(), p + "train_seeds",
                 "must not repeat a seed", Json(s));
  for (uint64_t seed : s) {
    config_require(seed >= 100, p + "train_seeds",
                   "must all be >= 100 (seeds 0..99 are reserved for evaluation)", Json(s));
  }
  config_require(frames_per_scene > 0, p + "frames_per_scene", "must be > 0", frames_per_scene);
  config_require(width > 0, p + "width", "must be > 0", width);
  config_require(height > 0, p + "height", "must be > 0", height);
  synth.validate(p + "synth");
}

std::vector<TrainingRoom> render_training_rooms(const TrainingRoomsConfig& c,
                                                const SdfSamplingConfig& sampling,
                                                const std::string& label) {
  const auto seeds = c.seeds();
  std::vector<TrainingRoom> rooms;
  Progress progress("render rooms", int64_t(seeds.size()));
  for (uint64_t seed : seeds) {
    const SynthDataset ds(c.room_config(seed, false));
    TrainingRoom r;
    r.seed = seed;
    r.bank = std::make_unique<RayBank>(sampling.min_depth_m, sampling.max_depth_m);
    for (int64_t i = 0; i < ds.size(); ++i) r.bank->add_frame(ds.frame(i));
    if (r.bank->num_rays() == 0) {
      throw Error(label + ": room seed " + std::to_string(seed) + " has no valid depth");
    }
    rooms.push_back(std::move(r));
    progress.advance();
  }
  return rooms;
}

}  // namespace higs
