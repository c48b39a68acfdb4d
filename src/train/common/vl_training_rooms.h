// The synthetic rooms that train the VL networks (VL decoder, VL encoders):
// rendered with their simulated features, lifted to 3D (a fixed share held
// out), each with a sparse VL grid allocated around its lifted points.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "core/grid/hierarchical_grid.h"
#include "slam/mapping/grid_builder.h"
#include "slam/semantics/feature_bank.h"
#include "slam/semantics/feature_lifting.h"
#include "train/common/training_rooms.h"

namespace higs {

struct VlRoomSettings {
  FeatureLiftingConfig lifting;
  GridBuilderConfig grid;  // the VL levels (sparse) and the box margin
  double allocation_distance_m = 0.05;
  GridInitConfig init;
  double holdout_fraction = 0.1;
  uint64_t seed = 0;  // lifting subsets and the held-out choice
};

struct VlTrainingRoom {
  uint64_t seed = 0;
  std::unique_ptr<FeatureBank> bank;
  HierarchicalGrid grid{nullptr};
};

// Renders the rooms of `seeds` (frames, image size and world settings from
// `rooms`); progress bar "render VL rooms". Throws higs::Error naming the
// seed of a room without lifted points.
std::vector<VlTrainingRoom> render_vl_training_rooms(const TrainingRoomsConfig& rooms,
                                                     const std::vector<uint64_t>& seeds,
                                                     const VlRoomSettings& settings, const std::string& label);

}  // namespace higs
