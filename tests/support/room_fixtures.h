// The rays of a small rendered synthetic room, for mapping tests.
#pragma once
#include <torch/types.h>

#include <memory>

#include "core/data/synth_dataset.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs::test {

// A synthetic room of `frames` geometry-only frames at width x height.
inline std::unique_ptr<SynthDataset> small_room(uint64_t seed, int64_t frames, int width = 160, int height = 120) {
  SynthDatasetConfig c;
  c.seed = seed;
  c.frames = frames;
  c.features = false;
  c.utterances = false;
  c.render.width = width;
  c.render.height = height;
  return std::make_unique<SynthDataset>(c);
}

inline RayBank synth_room_bank(uint64_t seed, int64_t frames, int width, int height,
                               const SdfSamplingConfig& sampling = {}) {
  const auto ds = small_room(seed, frames, width, height);
  RayBank bank(sampling.min_depth_m, sampling.max_depth_m);
  for (int64_t i = 0; i < ds->size(); ++i) bank.add_frame(ds->frame(i));
  return bank;
}

}  // namespace higs::test
