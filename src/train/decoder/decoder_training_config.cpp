#include <cmath>

#include "core/base/error.h"
#include "train/decoder/decoder_training.h"

namespace higs {

DecoderTrainingConfig DecoderTrainingConfig::from_json(const Json& j, const std::string& path) {
  DecoderTrainingConfig c;
  ConfigReader r(j, path);
  c.read(r);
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
  r.finish();
  c.validate(path);
  return c;
}

Json DecoderTrainingConfig::to_json() const {
  Json j = {{"epochs", epochs},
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
            {"init", init.to_json()}};
  write(j);
  return j;
}

void DecoderTrainingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  TrainingRoomsConfig::validate(path);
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
