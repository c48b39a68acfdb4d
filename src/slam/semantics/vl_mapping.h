// Joint SDF + vision-language mapping (Sec. 3.1 of the paper): the VL grid
// (sparse, 0.5 m / 0.1 m x 64 features by default, Sec. 3.1.3) over the SDF
// grid's bounds, allocated only around the lifted points, optimised with the
// SDF grid in one Adam step under L = L_sdf + weight * L_vl, with L_vl the
// cosine cost (vl_loss.h) of the frozen VL decoder at lifted points of the
// batch's frames.
#pragma once
#include <torch/types.h>

#include <map>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/grid_spec.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/vl_decoder.h"
#include "slam/semantics/feature_bank.h"
#include "slam/semantics/feature_lifting.h"

namespace higs {

struct VlMappingConfig {
  // "auto": map the VL field when the frames carry features; "on": require
  // features (error otherwise); "off": SDF only.
  std::string semantics = "auto";
  std::vector<LevelSpec> levels{{0.5, 64, true}, {0.1, 64, true}};
  // Every cell within this distance of a lifted point gets its 8 vertices.
  // 0 (the cells that hold lifted points): on synth:0 the VL grid takes
  // 8.5 MB instead of 12.1 MB at 0.05 m, with the same held-out cosine
  // similarity (0.951).
  double allocation_distance_m = 0.0;
  // VL samples per frame of a batch. 16 (was 64): the VL field starts from
  // its encoders' prediction and needs few updates. synth:0, 100 frames:
  // held-out cos-sim 0.9512 / 0.9500 / 0.9497 / 0.9497 at 64 / 32 / 16 / 8,
  // joint mapping 4.96 / 3.87 / 3.32 / 3.09 s; rooms 0-4 of
  // bench_grounding_free gave the same Acc@25 at 64 and 16 (Acc@50 of
  // category queries 0.618 at 64, 0.636 at 16).
  int64_t points_per_frame = 16;
  double weight = 1.0;             // of L_vl next to the SDF cost
  double learning_rate = 0.01;     // Adam step of the VL features
  // "lazy_adam" (the default: a batch touches a few hundred of the 64-wide
  // rows; slam/sdf/row_adam.h) or "adam" (every row every step).
  std::string optimiser = "lazy_adam";
  double holdout_fraction = 0.1;   // lifted points kept out for the metrics
  FeatureLiftingConfig lifting;
  GridInitConfig init{"normal", 0.01, "normal", 0.01};

  static VlMappingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// The VL grid spec: the SDF grid's bounds with the VL levels.
GridSpec vl_grid_spec(const GridSpec& sdf_spec, const VlMappingConfig& config);

// A VL grid over `spec` with rows allocated near `points` ([N,3] float32,
// grid frame), initialised by config.init.
HierarchicalGrid build_vl_grid(const GridSpec& spec, const torch::Tensor& points, const VlMappingConfig& config);

// Mean cosine similarity of decoded features against targets, overall and
// per label name: {"mean_cos_sim", "points", "per_category": {name: {"mean_cos_sim",
// "points"}}}. pred, target: [M,D]; labels [M] int32; names maps a label to
// its category (labels not in `names` count as "unknown").
Json vl_similarity_metrics(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& labels,
                           const std::map<int, std::string>& names);

}  // namespace higs
