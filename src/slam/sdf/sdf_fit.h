// The optimisation loop of SDF mapping (Sec. 4.1 of the paper, after iSDF),
// shared by grid mapping (local_mapper.h) and the MLP baseline
// (mlp_mapper.h) so that both see exactly the same rays, samples and costs.
// One epoch visits every frame's rays once: frames are shuffled and split
// into batches of frames_per_batch, and each batch draws fresh rays
// (sdf_sampling.h) for one optimiser step. A dataset with very few frames
// (e.g. 4 large Replica renders) would otherwise get a handful of steps per
// epoch, so the frames are visited repeatedly until an epoch holds at least
// min_rays_per_epoch rays.
#pragma once
#include <torch/optim/optimizer.h>

#include <functional>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "slam/sdf/observed_grid.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs {

// The schedule keys of a mapping config ("epochs", "frames_per_batch", ...),
// read and written flat into the owning config's object.
struct SdfFitSchedule {
  int epochs = 20;
  int frames_per_batch = 5;  // iSDF's window size
  bool shuffle_frames = true;
  uint64_t seed = 0;  // ray choice, sample jitter, frame order
  // 100 frames x 200 rays: the synthetic benchmark rooms' epoch.
  int64_t min_rays_per_epoch = 20000;
  SdfSamplingConfig sampling;
  SdfLossConfig loss;

  void read(ConfigReader& r);    // reads the keys above from the owner's object
  void write(Json& j) const;     // writes them into the owner's object
  void validate(const std::string& path) const;  // throws higs::Error
  // Passes over the frames per epoch for a bank of `frames` frames.
  int64_t passes_per_epoch(int64_t frames) const;
};

// Wall-clock seconds per phase of a fit.
struct MappingTimings {
  double setup_s = 0;     // model / grid construction
  double encoder_s = 0;   // learned initialisation (Algorithm 1, lines 2-4)
  double sampling_s = 0;  // ray sampling
  double forward_s = 0;   // model evaluation and loss
  double backward_s = 0;  // autograd
  double step_s = 0;      // optimiser update
  double observed_s = 0;  // observed-grid marks
  double extra_s = 0;     // the extra cost's forward (joint VL mapping), inside forward_s
  double total_s = 0;
  Json to_json() const;
};

// Mean costs per epoch and counters.
struct SdfFitHistory {
  std::vector<double> epoch_loss;  // mean total cost per epoch
  std::vector<double> epoch_near_surface, epoch_free_space;
  std::vector<double> epoch_extra;  // mean extra cost per epoch (joint VL mapping; empty without)
  int64_t steps = 0;
  int64_t samples = 0;  // supervision samples seen over all steps
  // {"loss": [...], "near_surface": [...], "free_space": [...]} (+ "extra": [...])
  Json history_json() const;
};

// points: [M,3] float32, world -> predicted SDF [M], differentiable in the
// optimised parameters.
using SdfPredictor = std::function<torch::Tensor(const torch::Tensor& points)>;

// The cost of one step's samples, differentiable in the optimised parameters:
// sdf_loss(predict(points), bound) (sdf_cost_of), or a fused equivalent
// (fused_sdf_cost.h) when the decoder is frozen.
using SdfCost = std::function<SdfLossTerms(const SdfSamples& samples)>;
SdfCost sdf_cost_of(const SdfPredictor& predict, const SdfLossConfig& loss);

struct SdfFitHooks {
  std::function<void(int epoch)> before_epoch;  // e.g. a coarse-to-fine switch
  std::function<void(int epochs_done)> after_epoch;  // e.g. snapshots of the map
  // A cost added to the SDF cost of each step before the one backward pass
  // (joint VL mapping: one optimiser step covers both). Gets the step's
  // frames ([B] int64, RayBank order) and the fit's generator; returns a
  // scalar.
  std::function<torch::Tensor(const torch::Tensor& frame_ids, at::Generator& generator)> extra_cost;
};

// Runs schedule.epochs epochs of `optimizer` on `cost` over the rays of
// `bank`, marking every sample in `observed`. Progress is shown under
// `label`. Throws higs::Error when the bank has no valid ray.
void fit_sdf(const RayBank& bank, const SdfCost& cost, torch::optim::Optimizer& optimizer,
             const SdfFitSchedule& schedule, ObservedGridBuilder& observed, const std::string& label,
             SdfFitHistory& history, MappingTimings& timings, const SdfFitHooks& hooks = {});
// The same with the schedule's cost of `predict` (sdf_cost_of).
void fit_sdf(const RayBank& bank, const SdfPredictor& predict, torch::optim::Optimizer& optimizer,
             const SdfFitSchedule& schedule, ObservedGridBuilder& observed, const std::string& label,
             SdfFitHistory& history, MappingTimings& timings, const SdfFitHooks& hooks = {});

}  // namespace higs
