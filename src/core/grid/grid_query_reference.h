// Slow reference for grid_query (same contract, same result): plain
// differentiable tensor ops, explicit gathers of the 8 cell corners per level
// and trilinear weights, gradients by autograd. Used by the tests and by
// tools/bench/bench_query to check and to measure the fused op against.
#pragma once
#include <torch/types.h>

#include <vector>

#include "core/grid/grid_spec.h"

namespace higs {

// Contract of grid_query (core/grid_query.h): points [N,3] float32/float64,
// features F_l [N_l, d_l], index Q_l [X,Y,Z] int32 for sparse levels;
// returns [N, sum_l d_l].
torch::Tensor grid_query_reference(const torch::Tensor& points, const GridSpec& spec,
                                   const std::vector<torch::Tensor>& features,
                                   const std::vector<torch::Tensor>& index,
                                   const std::vector<bool>& enabled = {});

}  // namespace higs
