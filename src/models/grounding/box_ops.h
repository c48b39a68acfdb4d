// Axis-aligned 3D boxes as the grounding network predicts them, in the
// paper's (xmin, ymin, zmin, xmax, ymax, zmax) layout (Sec. 3.3.1, P_box),
// with the differentiable overlap measures of its loss (App. B.3):
// generalised IoU (Rezatofighi et al., CVPR 2019: GIoU = IoU - |C \ U| / |C|
// with C the smallest enclosing box) and the L1 distance of the corners.
#pragma once
#include <torch/types.h>

namespace higs {

// centre: [...,3]; size_raw: [...,3] unconstrained -> [...,6] xyzxyz with
// size = softplus(size_raw) (always positive, smooth near 0).
torch::Tensor boxes_from_centre_size(const torch::Tensor& centre, const torch::Tensor& size_raw);

// The inverse for positive sizes: boxes [...,6] -> {centre [...,3], size_raw
// [...,3]} (size_raw = log(exp(size) - 1)).
std::pair<torch::Tensor, torch::Tensor> centre_size_from_boxes(const torch::Tensor& boxes);

// boxes: [...,6] -> volumes [...] (0 for inverted extents).
torch::Tensor box_volume(const torch::Tensor& boxes);

// Pairwise generalised IoU: a [M,6], b [K,6] -> [M,K] in [-1, 1].
// Differentiable in both; degenerate (zero-volume) pairs give the limit
// through a small epsilon instead of NaN.
torch::Tensor box_giou_pairwise(const torch::Tensor& a, const torch::Tensor& b);

// Pairwise IoU: a [M,6], b [K,6] -> [M,K] in [0, 1].
torch::Tensor box_iou_pairwise(const torch::Tensor& a, const torch::Tensor& b);

// Pairwise L1 distance of the six coordinates: [M,6], [K,6] -> [M,K].
torch::Tensor box_l1_pairwise(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace higs
