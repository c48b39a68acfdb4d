// Fused query of every level of a hierarchical grid (Definition 1, Eq. 1-2 of
// the paper; docs/ARCHITECTURE.md):
//   f(x) = concat_l  sum_{i in cell_l(x)} k_l(x, z_{l,i}) F_l[q_l(i)],
// with the trilinear kernel k_l over the 8 vertices of the level-l cell that
// holds x. One custom autograd function covers all levels, forward and
// backward, with gradients to the features of every level and to the points
// (tracking and alignment move the points).
//
// First-order only: the backward is not itself differentiable, so double
// backward (e.g. an Eikonal term through autograd) is not supported; the
// mapping, tracking and alignment losses need first derivatives only.
#pragma once
#include <torch/types.h>

#include <vector>

#include "core/grid/grid_spec.h"

namespace higs {

// points:   [N,3] float32 or float64, grid (submap) frame. Converted to the
//           features' dtype (autograd passes the gradient back through it).
// features: one tensor per level of `spec`, F_l [N_l, d_l], one floating dtype
//           and the points' device. Dense level: N_l = X*Y*Z, vertex (x,y,z)
//           at row x*Y*Z + y*Z + z. Sparse level: any N_l >= 0.
// index:    one tensor per level: sparse level Q_l [X,Y,Z] int32 with values
//           in [-1, N_l) (-1 = no feature, treated as a zero feature); dense
//           level: ignored (may be undefined). The values are trusted (the
//           HierarchicalGrid keeps them valid); they are not range-checked per call.
// enabled:  one flag per level, empty = all on; a disabled level yields zeros
//           and no gradient.
// returns:  [N, sum_l d_l], level l in columns [offset_l, offset_l + d_l).
//           Rows of points outside [bounds_min, bounds_max] (or NaN) are zero.
// On a cell face the lower cell index is floor((x - min) / voxel) (clamped to
// the last cell), so the point gradient there is the one-sided derivative of that cell.
torch::Tensor grid_query(const torch::Tensor& points, const GridSpec& spec,
                         const std::vector<torch::Tensor>& features,
                         const std::vector<torch::Tensor>& index,
                         const std::vector<bool>& enabled = {});

}  // namespace higs
