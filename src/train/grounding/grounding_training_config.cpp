#include "train/grounding/grounding_training.h"

#include <cmath>

namespace higs {

GroundingTrainingConfig::GroundingTrainingConfig() {
  first_seed = 3000;
  num_scenes = 120;
  frames_per_scene = 60;
  width = 320;
  height = 240;
}

GroundingTrainingConfig GroundingTrainingConfig::from_json(const Json& j, const std::string& path) {
  GroundingTrainingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.section("net", c.net);
  r.section("loss", c.loss);
  r.section("mapping", c.mapping);
  r.section("input", c.input);
  r.get("epochs", c.epochs);
  r.get("learning_rate", c.learning_rate);
  r.get("utterances_per_item", c.utterances_per_item);
  r.get("items_per_step", c.items_per_step);
  r.get("max_utterances_per_room", c.max_utterances_per_room);
  r.get("skip_unseen_targets", c.skip_unseen_targets);
  r.get("swa_epochs", c.swa_epochs);
  r.get("grad_clip_norm", c.grad_clip_norm);
  r.get("checkpoint_every", c.checkpoint_every);
  r.get("seed", c.seed);
  r.get("object_points", c.object_points);
  r.finish();
  c.validate(path);
  return c;
}

Json GroundingTrainingConfig::to_json() const {
  Json j = {{"net", net.to_json()},
            {"loss", loss.to_json()},
            {"mapping", mapping.to_json()},
            {"input", input.to_json()},
            {"epochs", epochs},
            {"learning_rate", learning_rate},
            {"utterances_per_item", utterances_per_item},
            {"items_per_step", items_per_step},
            {"max_utterances_per_room", max_utterances_per_room},
            {"skip_unseen_targets", skip_unseen_targets},
            {"swa_epochs", swa_epochs},
            {"grad_clip_norm", grad_clip_norm},
            {"checkpoint_every", checkpoint_every},
            {"seed", seed},
            {"object_points", object_points}};
  write(j);
  return j;
}

void GroundingTrainingConfig::validate(const std::string& path) const {
  TrainingRoomsConfig::validate(path);
  net.validate(config_key_path(path, "net"));
  loss.validate(config_key_path(path, "loss"));
  mapping.validate(config_key_path(path, "mapping"));
  input.validate(config_key_path(path, "input"));
  config_require(input.kind != "cloud" || !net.use_sdf, config_key_path(path, "net.use_sdf"),
                 "must be false with input.kind \"cloud\": a raw cloud has no SDF features", net.use_sdf);
  config_require(input.kind != "cloud" || net.vl_input == "decoded", config_key_path(path, "net.vl_input"),
                 "must be \"decoded\" with input.kind \"cloud\": the cloud carries the lifted features themselves",
                 net.vl_input);
  config_require(epochs >= 0, config_key_path(path, "epochs"), "must be >= 0", epochs);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, config_key_path(path, "learning_rate"),
                 "must be > 0", learning_rate);
  config_require(utterances_per_item > 0, config_key_path(path, "utterances_per_item"), "must be > 0",
                 utterances_per_item);
  config_require(items_per_step > 0, config_key_path(path, "items_per_step"), "must be > 0", items_per_step);
  config_require(max_utterances_per_room >= 0, config_key_path(path, "max_utterances_per_room"), "must be >= 0",
                 max_utterances_per_room);
  config_require(swa_epochs >= 0 && swa_epochs <= epochs, config_key_path(path, "swa_epochs"),
                 "must be in [0, epochs]", swa_epochs);
  config_require(std::isfinite(grad_clip_norm) && grad_clip_norm >= 0, config_key_path(path, "grad_clip_norm"),
                 "must be >= 0", grad_clip_norm);
  config_require(checkpoint_every >= 0, config_key_path(path, "checkpoint_every"), "must be >= 0", checkpoint_every);
  config_require(object_points > 0, config_key_path(path, "object_points"), "must be > 0", object_points);
}

Json GroundingTrainingResult::Epoch::to_json() const {
  return {{"total", total}, {"token", token}, {"l1", l1}, {"giou", giou}, {"mask_bce", mask_bce},
          {"mask_dice", mask_dice}, {"selection", selection}};
}

}  // namespace higs
