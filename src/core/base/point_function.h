// A field sampled at points, the one function type every consumer of a
// field takes (meshing, slices, metrics): the SDF of a map, an MLP, a TSDF.
#pragma once
#include <torch/types.h>

#include <functional>

namespace higs {

// points: [N,3] float32 -> [N] (SDF values float32, or bool validity).
using PointFunction = std::function<torch::Tensor(const torch::Tensor& points)>;

}  // namespace higs
