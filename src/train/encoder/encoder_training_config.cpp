#include <cmath>

#include "core/base/error.h"
#include "train/encoder/encoder_training.h"

namespace higs {

EncoderTrainingConfig EncoderTrainingConfig::from_json(const Json& j, const std::string& path) {
  EncoderTrainingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("epochs_per_level", c.epochs_per_level);
  r.get("learning_rate", c.learning_rate);
  r.get("pose_noise_rotation_deg", c.pose_noise_rotation_deg);
  r.get("pose_noise_translation_m", c.pose_noise_translation_m);
  r.get("encoder_rays", c.encoder_rays);
  r.get("loss_samples", c.loss_samples);
  r.get("checkpoint_every", c.checkpoint_every);
  r.get("seed", c.seed);
  r.section("encoder", c.encoder);
  r.section("sampling", c.sampling);
  r.section("loss", c.loss);
  r.section("grid", c.grid);
  r.finish();
  c.validate(path);
  return c;
}

Json EncoderTrainingConfig::to_json() const {
  Json j = {{"epochs_per_level", epochs_per_level},
            {"learning_rate", learning_rate},
            {"pose_noise_rotation_deg", pose_noise_rotation_deg},
            {"pose_noise_translation_m", pose_noise_translation_m},
            {"encoder_rays", encoder_rays},
            {"loss_samples", loss_samples},
            {"checkpoint_every", checkpoint_every},
            {"seed", seed},
            {"encoder", encoder.to_json()},
            {"sampling", sampling.to_json()},
            {"loss", loss.to_json()},
            {"grid", grid.to_json()}};
  write(j);
  return j;
}

void EncoderTrainingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  TrainingRoomsConfig::validate(path);
  config_require(epochs_per_level >= 0, p + "epochs_per_level", "must be >= 0", epochs_per_level);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate",
                 "must be > 0", learning_rate);
  config_require(std::isfinite(pose_noise_rotation_deg) && pose_noise_rotation_deg >= 0,
                 p + "pose_noise_rotation_deg", "must be >= 0", pose_noise_rotation_deg);
  config_require(std::isfinite(pose_noise_translation_m) && pose_noise_translation_m >= 0,
                 p + "pose_noise_translation_m", "must be >= 0", pose_noise_translation_m);
  config_require(encoder_rays > 0, p + "encoder_rays", "must be > 0", encoder_rays);
  config_require(loss_samples > 0, p + "loss_samples", "must be > 0", loss_samples);
  config_require(checkpoint_every >= 0, p + "checkpoint_every", "must be >= 0", checkpoint_every);
  encoder.validate(p + "encoder");
  config_require(encoder.input_channels == 4, p + "encoder.input_channels",
                 "must be 4 (3 residuals + occupancy)", encoder.input_channels);
  sampling.validate(p + "sampling");
  loss.validate(p + "loss");
  grid.validate(p + "grid");
  for (const auto& l : grid.levels) {
    config_require(!l.sparse, p + "grid.levels", "SDF encoders need dense levels", l.sparse);
  }
}

}  // namespace higs
