#include "cli/train/training_sidecar.h"

namespace higs::cli {

Json training_rooms_record(const TrainingRoomsConfig& c, const std::string& kind) {
  return {{"kind", kind},
          {"train_seeds", c.seeds_json()},
          {"evaluation_seeds", "0..99 (never used for training)"},
          {"frames_per_scene", c.frames_per_scene},
          {"image", std::to_string(c.width) + "x" + std::to_string(c.height)}};
}

}  // namespace higs::cli
