// Which vertices of a grid level lie near observed surface points: the cells
// that a sparse level allocates (Sec. 4.1, "we only store features for the
// near-surface grids").
#pragma once
#include <torch/types.h>

#include "core/grid/grid_spec.h"

namespace higs {

// Marks every vertex of each level-`level` cell whose box is within distance_m
// (Euclidean, point to box) of at least one point.
// points: [N,3] floating, grid frame, any device (read on the CPU); points
// outside the bounds still mark cells inside that are within reach.
// returns: [X,Y,Z] bool on the CPU.
torch::Tensor mark_vertices_near(const GridSpec& spec, int level, const torch::Tensor& points,
                                 double distance_m);

// The linear vertex id (x*Y*Z + y*Z + z) of every feature row of a sparse
// level, in row order: index Q_l [X,Y,Z] int32 -> [N_l] int64. Gathers a dense
// [X*Y*Z, d] prediction (an encoder's) into the level's rows.
torch::Tensor stored_vertex_ids(const torch::Tensor& index);

}  // namespace higs
