#include "train/common/vl_training_rooms.h"

#include <ATen/CPUGeneratorImpl.h>

#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/data/synth_dataset.h"
#include "slam/semantics/vl_mapping.h"

namespace higs {

std::vector<VlTrainingRoom> render_vl_training_rooms(const TrainingRoomsConfig& c, const std::vector<uint64_t>& seeds,
                                                     const VlRoomSettings& s, const std::string& label) {
  std::vector<VlTrainingRoom> rooms;
  Progress progress("render VL rooms", int64_t(seeds.size()));
  for (uint64_t seed : seeds) {
    const SynthDataset ds(c.room_config(seed, true));
    VlTrainingRoom r;
    r.seed = seed;
    r.bank = std::make_unique<FeatureBank>(s.holdout_fraction, s.seed + seed);
    auto gen = at::make_generator<at::CPUGeneratorImpl>(s.seed * 7919 + seed);
    for (int64_t i = 0; i < ds.size(); ++i) {
      const Frame f = ds.frame(i);
      r.bank->add_frame(lift_frame_features(f, f.T_world_sensor, s.lifting, gen));
    }
    if (r.bank->num_points() == 0) {
      throw Error(label + ": room seed " + std::to_string(seed) + " has no lifted points");
    }
    VlMappingConfig vc;
    vc.levels = s.grid.levels;
    vc.allocation_distance_m = s.allocation_distance_m;
    vc.init = s.init;
    r.grid = build_vl_grid(build_grid_spec(r.bank->points(), s.grid), r.bank->points(), vc);
    rooms.push_back(std::move(r));
    progress.advance();
  }
  return rooms;
}

}  // namespace higs
