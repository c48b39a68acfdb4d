// Pre-training of the SDF initialisation encoders (Sec. 4.2, Eq. 17 and App.
// B.2 of the paper; docs/ARCHITECTURE.md): level by level, coarse to fine, each
// encoder E_l learns to predict F_l from the residuals of the levels before
// it (slam/sdf_encoder_init.h) so that the frozen pre-trained decoder fits
// the room's samples: loss = the mapping cost (Sec. 4.1) of
// h(x; F_{0:l-1}, E_l(r), 0). Earlier levels come from the encoders already
// trained; finer levels are zero. Pose errors at mapping time are simulated
// by perturbing every frame's pose each epoch (1 deg per axis, 1 cm per
// axis, App. B.2); depth noise comes from the rendered rooms.
//
// The encoders see the same number of rays as at mapping time
// (encoder_rays, the mapping's min_rays_per_epoch), spread over the room's
// frames; the loss is evaluated on a random subset of their samples
// (loss_samples) to keep a step cheap. The paper trains 1000 epochs per
// level on a GPU; the defaults here are sized for a 2-core CPU.
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "models/decoders/sdf_decoder.h"
#include "models/encoders/sdf_encoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"
#include "train/common/training_rooms.h"

namespace higs {

struct EncoderTrainingConfig : TrainingRoomsConfig {
  int epochs_per_level = 150;
  double learning_rate = 1e-3;         // App. B.2
  double pose_noise_rotation_deg = 1.0;  // App. B.2, per axis
  double pose_noise_translation_m = 0.01;
  int64_t encoder_rays = 20000;        // rays pooled per room and step (mapping: min_rays_per_epoch)
  int64_t loss_samples = 60000;        // samples the loss is evaluated on per room and step
  int checkpoint_every = 10;           // epochs; 0 = only at the end of each level
  uint64_t seed = 0;
  SdfEncoderConfig encoder;            // output_dim is set per level from the grid
  SdfSamplingConfig sampling;
  SdfLossConfig loss;
  GridBuilderConfig grid;

  static EncoderTrainingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct EncoderTrainingResult {
  std::vector<SdfEncoder> encoders;            // one per level, eval mode
  std::vector<std::vector<double>> epoch_loss;  // per level: mean cost per epoch
  // Per level: the cost of the same first-epoch samples with F_l = 0 (the
  // coarser levels from their encoders): what the encoder has to beat.
  std::vector<double> zero_init_loss;
  int resumed_level = -1, resumed_epoch = 0;  // -1 = fresh start
  double train_time_s = 0, data_time_s = 0;
};

// Trains one encoder per grid level through the frozen `decoder`. With a
// non-empty checkpoint_path the state (encoders, optimiser, level, epoch,
// history) is written there every checkpoint_every epochs and at the end of
// every level; resume = true continues from it (throws higs::Error when it is
// missing or was made with other rooms, levels or encoder settings).
EncoderTrainingResult train_sdf_encoders(const EncoderTrainingConfig& config, SdfDecoder decoder,
                                         const std::string& checkpoint_path, bool resume);

// Perturbs poses (R [F,3,3], t [F,3] float32): R' = exp(w) R, t' = t + v with
// w ~ N(0, rotation_rad^2 I), v ~ N(0, translation_m^2 I) per frame.
std::pair<torch::Tensor, torch::Tensor> perturb_poses(const torch::Tensor& R, const torch::Tensor& t,
                                                      double rotation_rad, double translation_m,
                                                      at::Generator generator);

}  // namespace higs
