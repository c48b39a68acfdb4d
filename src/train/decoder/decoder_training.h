// Pre-training of the SDF decoder (App. B.1 of the paper; docs/ARCHITECTURE.md):
// many synthetic rooms share one decoder, each room has its own feature grid;
// decoder and grids are optimised jointly under the mapping cost of Sec. 4.1
// with Adam, coarse to fine (only the coarse level for the first
// coarse_only_epochs epochs, then all levels). Afterwards the grids are
// thrown away and the decoder is kept.
//
// Seeds: the default training rooms are synth seeds 1000..1023; evaluation
// (tests, benchmarks, the demo) uses seeds 0..99, so no evaluated room is
// ever seen in training. The paper trains on 6 Replica scenes x 128 views for
// 1200 epochs on a GPU; the defaults here are sized for a 2-core CPU (about
// half an hour with other work on the machine): 24 rooms x 12 views at
// 160x120, 80 epochs, fine level from epoch 16.
#pragma once
#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/data/synth_dataset.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"
#include "train/common/training_rooms.h"

namespace higs {

// The rooms (seeds, frames, image size, world settings; training_rooms.h) plus the schedule.
struct DecoderTrainingConfig : TrainingRoomsConfig {
  int epochs = 80;
  int coarse_only_epochs = 15;  // App. B.1: fine levels on after 200 of 1200 epochs
  int frames_per_batch = 6;
  double decoder_learning_rate = 1e-3;  // App. B.1
  double feature_learning_rate = 0.02;  // the mapping step size, so features live at mapping scale
  int checkpoint_every = 10;            // epochs; 0 = only at the end
  uint64_t seed = 0;                    // ray sampling and decoder initialisation
  SdfDecoderConfig decoder;
  SdfSamplingConfig sampling;
  SdfLossConfig loss;
  GridBuilderConfig grid;
  GridInitConfig init;

  static DecoderTrainingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct DecoderTrainingResult {
  SdfDecoder decoder{nullptr};
  std::vector<double> epoch_loss;  // mean total cost per epoch (all rooms)
  std::vector<double> epoch_near_surface, epoch_free_space;
  int epochs_done = 0;
  int resumed_from_epoch = 0;  // 0 = fresh start
  double train_time_s = 0;     // this run only
  double data_time_s = 0;      // rendering the rooms
};

// Trains the decoder. With a non-empty checkpoint_path the whole state
// (decoder, grids, optimiser moments, epoch, loss history) is written there
// every checkpoint_every epochs and at the end (atomically); with resume =
// true training continues from that file (throws higs::Error when it is
// missing or was made with another room set or decoder shape).
DecoderTrainingResult train_sdf_decoder(const DecoderTrainingConfig& config,
                                        const std::string& checkpoint_path, bool resume);

}  // namespace higs
