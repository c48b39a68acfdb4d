#include <cmath>
#include <set>

#include "core/error.h"
#include "train/decoder_training.h"

namespace higs {

DecoderTrainingConfig DecoderTrainingConfig::from_json(const Json& j, const std::string& path) {
  DecoderTrainingConfig c;
  ConfigReader r(j, path);
  r.get("train_seeds", c.train_seeds);
  r.get("first_seed", c.first_seed);
  r.get("num_scenes", c.num_scenes);
  r.get("frames_per_scene", c.frames_per_scene);
  r.get("width", c.width);
  r.get("height", c.height);
  r.get("epochs", c.epochs);
  r.get("coarse_only_epochs", c.coarse_only_epochs);
  r.get("frames_per_batch", c.frames_per_batch);
  r.get("decoder_learning_rate", c.decoder_learning_rate);
  r.get("feature_learning_rate", c.feature_learning_rate);
  r.get("checkpoint_every", c.checkpoint_every);
  r.get("seed", c.seed);
  r.section("decoder", c.decoder);
  r.section("sampling", c.sampling);
  r.section("loss", c.loss);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.section("synth", c.synth);
  r.finish();
  c.validate(path);
  return c;
}

Json DecoderTrainingConfig::to_json() const {
  Json seeds = Json::array();
  for (auto s : train_seeds) seeds.push_back(s);
  return {{"train_seeds", seeds},
          {"first_seed", first_seed},
          {"num_scenes", num_scenes},
          {"frames_per_scene", frames_per_scene},
          {"width", width},
          {"height", height},
          {"epochs", epochs},
          {"coarse_only_epochs", coarse_only_epochs},
          {"frames_per_batch", frames_per_batch},
          {"decoder_learning_rate", decoder_learning_rate},
          {"feature_learning_rate", feature_learning_rate},
          {"checkpoint_every", checkpoint_every},
          {"seed", seed},
          {"decoder", decoder.to_json()},
          {"sampling", sampling.to_json()},
          {"loss", loss.to_json()},
          {"grid", grid.to_json()},
          {"init", init.to_json()},
          {"synth", synth.to_json()}};
}

std::vector<uint64_t> DecoderTrainingConfig::seeds() const {
  if (!train_seeds.empty()) return train_seeds;
  std::vector<uint64_t> s;
  for (int i = 0; i < num_scenes; ++i) s.push_back(first_seed + uint64_t(i));
  return s;
}

void DecoderTrainingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(num_scenes > 0, p + "num_scenes", "must be > 0", num_scenes);
  const auto s = seeds();
  config_require(std::set<uint64_t>(s.begin(), s.end()).size() == s.size(), p + "train_seeds",
                 "must not repeat a seed", Json(s));
  // Seeds 0..99 are the evaluation rooms (tests, benchmarks, demo): never train on them.
  for (uint64_t seed : s) {
    config_require(seed >= 100, p + "train_seeds",
                   "must all be >= 100 (seeds 0..99 are reserved for evaluation)", Json(s));
  }
  config_require(frames_per_scene > 0, p + "frames_per_scene", "must be > 0", frames_per_scene);
  config_require(width > 0, p + "width", "must be > 0", width);
  config_require(height > 0, p + "height", "must be > 0", height);
  config_require(epochs >= 0, p + "epochs", "must be >= 0", epochs);
  config_require(coarse_only_epochs >= 0, p + "coarse_only_epochs", "must be >= 0",
                 coarse_only_epochs);
  config_require(frames_per_batch > 0, p + "frames_per_batch", "must be > 0", frames_per_batch);
  config_require(std::isfinite(decoder_learning_rate) && decoder_learning_rate > 0,
                 p + "decoder_learning_rate", "must be > 0", decoder_learning_rate);
  config_require(std::isfinite(feature_learning_rate) && feature_learning_rate > 0,
                 p + "feature_learning_rate", "must be > 0", feature_learning_rate);
  config_require(checkpoint_every >= 0, p + "checkpoint_every", "must be >= 0", checkpoint_every);
  decoder.validate(p + "decoder");
  sampling.validate(p + "sampling");
  loss.validate(p + "loss");
  grid.validate(p + "grid");
  init.validate(p + "init");
}

}  // namespace higs
