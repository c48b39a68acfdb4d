// Pre-training of the vision-language decoder D_vl (App. B.1 of the paper;
// docs/ARCHITECTURE.md): many synthetic rooms share one decoder, each room
// has its own sparse VL grid allocated around its lifted points; decoder and
// grids are optimised jointly under the cosine cost (slam/semantics/vl_loss.h)
// with Adam. As in the paper, rooms are streamed in chunks to bound memory
// (the paper: 100 scenes per chunk, 40 epochs per chunk, batches of 10
// scenes, up to 30,000 points per scene); a chunk's grids are dropped when
// training moves on, the decoder and its optimiser state carry over.
//
// Seeds: training rooms start at 2000 (seeds 0..99 are for evaluation and
// 1000.. train the SDF networks; separate rooms keep the two pre-trainings
// independent).
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/vl_decoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/semantics/feature_lifting.h"
#include "train/common/training_rooms.h"

namespace higs {

struct VlDecoderTrainingConfig : TrainingRoomsConfig {
  int scenes_per_chunk = 16;
  int epochs_per_chunk = 40;       // App. B.1
  int rounds = 1;                  // passes over all chunks (each with fresh grids)
  int scenes_per_batch = 8;        // App. B.1: 10
  int64_t points_per_scene = 4096; // per step (App. B.1: up to 30,000)
  double decoder_learning_rate = 1e-3;  // App. B.1
  double feature_learning_rate = 0.01;  // the VL mapping step size
  double holdout_fraction = 0.1;        // lifted points kept out for the held-out cos-sim
  // Optional discriminative term next to the cosine cost (not in the paper;
  // 0 = off): per step, InfoNCE of each point's decoded feature (512 per
  // room) against the distinct target features of all the step's rooms
  // (temperature contrastive_temperature), so that targets that differ
  // little (one category in two colours) must still be told apart.
  double contrastive_weight = 0.0;
  double contrastive_temperature = 0.02;
  double allocation_distance_m = 0.05;
  uint64_t seed = 0;
  // The paper's widths with the linear skip (vl_decoder.h): the plain MLP
  // trained here lost the colour part of the features on held-out rooms.
  VlDecoderConfig decoder{128, {256, 256, 512, 512}, 768, /*linear_skip=*/true};
  FeatureLiftingConfig lifting;
  GridBuilderConfig grid{0.3, {{0.5, 64, true}, {0.1, 64, true}}, 200000, 200.0};
  GridInitConfig init{"normal", 0.01, "normal", 0.01};

  VlDecoderTrainingConfig();  // the room defaults: seeds 2000.., 64 rooms x 16 frames
  static VlDecoderTrainingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct VlDecoderTrainingResult {
  VlDecoder decoder{nullptr};
  std::vector<double> chunk_loss;         // mean cosine cost of each chunk's last epoch
  std::vector<double> chunk_held_out_cos; // mean cos-sim at the chunk's held-out points after training
  int chunks_done = 0;
  int resumed_from_chunk = 0;
  double train_time_s = 0;
  double data_time_s = 0;
};

// Trains the decoder; with a checkpoint path the decoder, its optimiser and
// the history are written after every chunk, and resume = true continues
// after the last finished chunk (throws higs::Error for a missing file or
// another room set / decoder shape).
VlDecoderTrainingResult train_vl_decoder(const VlDecoderTrainingConfig& config,
                                         const std::string& checkpoint_path, bool resume);

}  // namespace higs
