// Local SDF mapping (Algorithm 1 of the paper; docs/ARCHITECTURE.md): from posed
// depth frames, build a grid covering the observed points, start its
// features from the encoders' prediction ("full") or at random ("no-e",
// "no-ed"), then optimise them with Adam through
// the frozen, pre-trained SDF decoder for E epochs under the iSDF-style cost
// of Sec. 4.1 (sdf_loss.h), with the epoch loop of sdf_fit.h.
#pragma once
#include <torch/types.h>

#include <functional>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"
#include "models/encoders/sdf_encoder.h"
#include "models/fields/sdf_field.h"
#include "models/decoders/vl_decoder.h"
#include "models/encoders/vl_encoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/semantics/feature_bank.h"
#include "slam/semantics/vl_mapping.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_fit.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"

namespace higs {

// The schedule (epochs, batches, sampling, costs; sdf_fit.h) plus the grid.
struct LocalMappingConfig : SdfFitSchedule {
  // Ten frames per step (the fit's default, iSDF's window, is five): twice
  // the samples per Adam step and half the steps. Over synthetic rooms 0..4
  // and 10..14 (README, "Mapping speed") it mapped 14 % faster (the dense
  // Adam pass is per step) with a higher mean F-score (92.3 vs 91.7 %) and
  // a lower mean Chamfer-L1 (2.64 vs 2.68 cm).
  LocalMappingConfig() { frames_per_batch = 10; }

  // Adam step size for the grid features. The paper gives none for mapping;
  // tuned on held-out synthetic rooms 0..4: 0.01 beats 0.02 and 0.05 (README).
  double learning_rate = 0.01;
  // Coarse-to-fine: for the first coarse_only_epochs epochs only level 0 is
  // optimised (finer levels contribute zeros); 0 = all levels from the start.
  int coarse_only_epochs = 0;
  double observed_voxel_m = 0.0;  // observed-grid spacing; 0 = the finest level's voxel
  // Where the optimisation starts (the variants of the paper's Table 7):
  //   "full":  pre-trained decoder, features predicted level by level by the
  //            encoders (Algorithm 1); needs one encoder per level (the
  //            shipped weights/sdf_encoder_l<k>.pt); the default;
  //   "no-e":  pre-trained decoder, features from `init` (random);
  //   "no-ed": features from `init`, and a freshly initialised decoder
  //            optimised jointly with them (Adam, decoder_learning_rate).
  std::string initialisation = "full";
  double decoder_learning_rate = 1e-3;  // "no-ed" only (the pre-training step size)
  // Optimiser of the SDF grid features, both fused (slam/sdf/row_adam.h):
  // "adam" (every row every step, torch::optim::Adam's update; the default)
  // or "lazy_adam" (only the rows a step touched; faster, 0.2 cm worse
  // Chamfer-L1 on the demo room, see row_adam.h). The VL grid has its own
  // key (vl.optimiser); decoders trained with the map always get "adam".
  std::string grid_optimiser = "adam";
  // The step's SDF cost and VL cost through the frozen decoders as fused ops
  // (slam/sdf/fused_sdf_cost.h, slam/semantics/fused_vl_cost.h; same values
  // as the autograd path up to rounding). false = decoders and costs as
  // separate autograd ops. "no-ed" trains the decoders and always takes the
  // autograd path.
  bool fused_cost = true;
  // A dense 0.5 m level for free space and a sparse 0.1 m level stored only
  // near the observed surface (grid.sparse_distance_m), 4 features each: the
  // paper's geometry levels (Sec. 4.1.3) with the fine one sparse, which
  // keeps the F-score and Chamfer-L1 at 40-60 % of the dense map's memory on
  // the synthetic rooms (README, "SDF mapping against its baselines").
  GridBuilderConfig grid{0.3, {{0.5, 4, false}, {0.1, 4, true}}};
  GridInitConfig init;
  VlMappingConfig vl;  // the joint VL field (used when map_local gets VL input)

  static LocalMappingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct LocalMappingResult : SdfFitHistory {
  SdfField field{nullptr};             // grid (world = submap frame) + the frozen decoder
  HierarchicalGrid observed{nullptr};  // see slam/observed_grid.h
  MappingTimings timings;
  // Joint VL mapping only: the VL grid (same frame as the SDF grid) and the
  // decoder it was mapped with ("no-ed": a new one, trained with the map).
  HierarchicalGrid vl_grid{nullptr};
  VlDecoder vl_decoder{nullptr};
};

// The lifted points of the bank's frames (same frame order) and the
// pre-trained VL decoder: map_local then maps the VL field jointly.
// initialisation "full" also needs one VL encoder per VL level.
struct VlMappingInput {
  const FeatureBank* features = nullptr;
  VlDecoder decoder{nullptr};
  std::vector<VlEncoder> encoders;
  // Called after initialisation (0) and after every epoch with the VL grid
  // and decoder as they stand (e.g. to score the field against epochs).
  std::function<void(int epochs_done, const HierarchicalGrid& vl_grid, VlDecoder& decoder)> on_epoch;
};

// Cost of one batch of samples for a grid in the world frame and a decoder:
// decoder(grid.query(points)) against the ray bounds.
SdfLossTerms sdf_samples_loss(const HierarchicalGrid& grid, SdfDecoder& decoder,
                              const SdfSamples& samples, const SdfLossConfig& config);

// Called after every epoch with the number of epochs done and the field as
// it stands (e.g. to mesh intermediate maps); epoch 0 = after initialisation.
using MappingEpochCallback = std::function<void(int epochs_done, const SdfField& field)>;

// bank: the posed frames' rays (built with config.sampling's depth range).
// The decoder is frozen here (eval(), requires_grad off on its parameters)
// and shared by the returned field ("no-ed" replaces it by a new, trained
// one). encoders: one per grid level for "full", ignored otherwise. Throws
// higs::Error when the bank holds no valid ray, the decoder's input width
// does not match the grid levels or "full" has no encoders.
// vl (optional): joint VL mapping (vl_mapping.h) under config.vl; the VL
// decoder is frozen like the SDF decoder ("no-ed": replaced by a new one
// trained with the map).
LocalMappingResult map_local(const RayBank& bank, SdfDecoder decoder,
                             const LocalMappingConfig& config,
                             std::vector<SdfEncoder> encoders = {},
                             const MappingEpochCallback& on_epoch = {},
                             const VlMappingInput& vl = {});

// The encoders' input samples: every frame's rays at once, at least
// config.min_rays_per_epoch rays in all (the same rule at training time).
SdfSamples encoder_samples(const RayBank& bank, const SdfFitSchedule& config, at::Generator generator);

// Fills a ray bank from `frames` with the depth range of `sampling`.
RayBank make_ray_bank(const std::vector<Frame>& frames, const SdfSamplingConfig& sampling);

}  // namespace higs
