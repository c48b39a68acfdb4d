// Pre-training of the VL initialisation encoders (Sec. 3.2, App. B.2 of the
// paper; docs/ARCHITECTURE.md): both levels' encoders are trained jointly
// through the frozen pre-trained VL decoder with the cosine cost, level 1
// predicted from the residual of zero features, level 2 from the residual
// the level-1 prediction leaves (slam/semantics/vl_encoder_init.h); the loss
// is 0.25 x the cost with level 1 alone + 1 x the cost with both levels
// (App. B.2). Rooms: the first 32 of the VL decoder's training rooms
// (seeds 2000..2031; one step costs about 1.5 s on 2 cores, mostly the FPT
// block over the fine level's vertices).
// Sizes: the paper's encoder (point MLP 6 x 512, FPT 256) trains on a GPU;
// the default here is VlEncoderConfig::cpu() (3 x 128, FPT 64 / 4 heads),
// sized for a 2-core CPU; the paper's configuration stays selectable
// ("encoder": {...}).
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/decoders/vl_decoder.h"
#include "models/encoders/vl_encoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/semantics/feature_lifting.h"
#include "train/common/training_rooms.h"

namespace higs {

struct VlEncoderTrainingConfig : TrainingRoomsConfig {
  int epochs = 12;
  double learning_rate = 1e-3;               // App. B.2
  std::vector<double> level_weights{0.25, 1.0};  // App. B.2: coarse only, both levels
  int64_t points_per_room = 2048;            // lifted points per room and step
  int checkpoint_every = 5;                  // epochs; 0 = only at the end
  uint64_t seed = 0;
  double holdout_fraction = 0.1;
  double allocation_distance_m = 0.05;
  VlEncoderConfig encoder = VlEncoderConfig::cpu();
  FeatureLiftingConfig lifting;
  GridBuilderConfig grid{0.3, {{0.5, 64, true}, {0.1, 64, true}}, 200000, 200.0};

  VlEncoderTrainingConfig();  // rooms: seeds 2000..2031 (32 rooms x 16 frames at 160x120)
  static VlEncoderTrainingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct VlEncoderTrainingResult {
  std::vector<VlEncoder> encoders;  // one per level, eval mode
  std::vector<double> epoch_loss;   // weighted cost per epoch
  // Mean cosine similarity at the rooms' held-out points after encoding
  // (both levels), and with zero features (what the encoders must beat).
  double held_out_cos = 0, zero_cos = 0;
  int epochs_done = 0, resumed_from_epoch = 0;
  double train_time_s = 0, data_time_s = 0;
};

// decoder: the frozen VL decoder the encoders feed. Checkpoint (encoders,
// optimiser, history) every checkpoint_every epochs and at the end; resume
// continues from it (throws higs::Error for a missing file or another room
// set / encoder shape).
VlEncoderTrainingResult train_vl_encoders(const VlEncoderTrainingConfig& config, VlDecoder decoder,
                                          const std::string& checkpoint_path, bool resume);

}  // namespace higs
