// Feature lifting (Sec. 3.1 of the paper, Fig. feature lifting): the pixels of
// each instance mask that have valid depth become 3D points in the world
// frame carrying the mask's vision-language feature (SAM mask + CLIP
// feature per mask), or, for a dense [H,W,D] feature map, the pixel's own
// feature. Points are subsampled per mask (at most points_per_mask each), so
// a small object keeps as many points as a wall and is not drowned out in
// the VL cost.
#pragma once
#include <torch/types.h>

#include <ATen/core/Generator.h>

#include <string>

#include "core/base/config.h"
#include "core/sensor/frame.h"

namespace higs {

struct FeatureLiftingConfig {
  int64_t points_per_mask = 48;          // per mask and frame (all pixels when fewer)
  int64_t dense_points_per_frame = 2000; // dense [H,W,D] maps: pixels per frame
  double min_depth_m = 0.07;             // the mapping depth range
  double max_depth_m = 12.0;

  static FeatureLiftingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// Lifted points of one frame. Features are stored once per mask: point i
// carries features[feature_row[i]].
struct LiftedFeatures {
  torch::Tensor points;       // [N,3] float32, world
  torch::Tensor feature_row;  // [N] int64, row of `features`
  torch::Tensor features;     // [K,D] float32 (unit rows for the synthetic world)
  torch::Tensor label;        // [N] int32: dataset instance id of the mask, -1 unknown
};

// True when the frame carries VL features (per-mask tables or a dense map).
bool frame_has_features(const Frame& frame);

// Checks the frame's feature tensors against its depth image and each other
// (instance [H,W] int32 with rows in [-1, K); instance_features [K,D] float32
// finite; features [H,W,D]; instance_ids of size K when given). Throws
// higs::Error naming the frame's source and index.
void check_frame_features(const Frame& frame);

// Lifts an RGB-D frame with features (check_frame_features first) under the
// pose T_world_sensor. `generator` draws the per-mask subsets. A frame
// without features or a LiDAR frame gives zero points.
LiftedFeatures lift_frame_features(const Frame& frame, const Eigen::Matrix4d& T_world_sensor,
                                   const FeatureLiftingConfig& config, at::Generator generator);

}  // namespace higs
