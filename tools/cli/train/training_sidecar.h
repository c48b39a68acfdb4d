// The "data" record that every sidecar of weights trained on synthetic rooms
// carries (cli/common/sidecar.h holds the rest of the sidecar).
#pragma once
#include <string>

#include "core/base/config.h"
#include "train/common/training_rooms.h"

namespace higs::cli {

// {"kind", "train_seeds", "evaluation_seeds", "frames_per_scene", "image"}.
Json training_rooms_record(const TrainingRoomsConfig& rooms, const std::string& kind);

}  // namespace higs::cli
