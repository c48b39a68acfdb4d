// One sensor frame, as every loader and the synthetic world produce it.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/sensor/camera.h"

namespace higs {

enum class SensorKind { kRgbd, kLidar };

struct Frame {
  int64_t index = 0;
  double timestamp_s = 0.0;
  SensorKind sensor = SensorKind::kRgbd;

  // Ground-truth (or dataset-provided) pose: sensor points into the world frame.
  Eigen::Matrix4d T_world_sensor = Eigen::Matrix4d::Identity();

  // RGB-D: depth [H,W] float32 metres, 0 = invalid; camera intrinsics.
  torch::Tensor depth;
  PinholeCamera camera;
  // Optional colour [H,W,3] uint8 (RGB order).
  torch::Tensor rgb;

  // Optional vision-language features, per mask (the way SAM + CLIP lifting
  // produces them): instance [H,W] int32 (-1 = none) indexes rows of
  // instance_features [K,D] float32. Or a dense feature map [H,W,D] float32.
  torch::Tensor instance;
  torch::Tensor instance_features;
  torch::Tensor features;
  // Optional: the dataset's instance id of each row of instance_features
  // (synthetic world: scene ids, objects >= 0, background < 0), for
  // per-category evaluation; empty when unknown.
  std::vector<int> instance_ids;

  // LiDAR: points [N,3] float32 in the sensor frame.
  torch::Tensor points;

  // Where the frame came from (file name), for error messages.
  std::string source;
};

}  // namespace higs
