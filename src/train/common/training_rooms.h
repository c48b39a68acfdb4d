// The synthetic training rooms shared by decoder and encoder pre-training:
// seeds, frames per room, image size and the world settings, read flat from
// the owning config. Seeds 0..99 are the evaluation rooms (tests, benchmarks,
// demo) and are refused here, so no evaluated room is ever trained on; the
// default training rooms are seeds 1000..1023.
#pragma once
#include <torch/types.h>

#include <memory>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/data/synth_dataset.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs {

struct TrainingRoomsConfig {
  std::vector<uint64_t> train_seeds;  // empty = first_seed .. first_seed + num_scenes - 1
  uint64_t first_seed = 1000;
  int num_scenes = 24;
  int64_t frames_per_scene = 12;
  int width = 160;  // rendered image size (the camera keeps its field of view)
  int height = 120;
  // Rendering and scene settings (seed/frames/size are set per room from the fields above).
  SynthDatasetConfig synth;

  void read(ConfigReader& r);
  void write(Json& j) const;
  void validate(const std::string& path) const;  // throws higs::Error
  std::vector<uint64_t> seeds() const;
  Json seeds_json() const;
  // The synthetic dataset of room `seed`: the world settings with this
  // config's frames and image size, no utterances, VL features if asked.
  SynthDatasetConfig room_config(uint64_t seed, bool features) const;
};

struct TrainingRoom {
  uint64_t seed = 0;
  std::unique_ptr<RayBank> bank;  // the room's posed depth rays
};

// Renders every room (progress bar "render rooms"; `label`, e.g. "decoder
// training", prefixes errors). Throws higs::Error naming the seed of a room
// without valid depth.
std::vector<TrainingRoom> render_training_rooms(const TrainingRoomsConfig& config,
                                                const SdfSamplingConfig& sampling,
                                                const std::string& label);

}  // namespace higs
