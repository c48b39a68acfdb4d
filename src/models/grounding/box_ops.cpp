#include "models/grounding/box_ops.h"

#include "core/base/tensor_check.h"

namespace higs {
namespace {

constexpr double kBoxEps = 1e-9;

void check_boxes(const torch::Tensor& boxes, const char* what) {
  TORCH_CHECK(boxes.dim() >= 1 && boxes.size(-1) == 6, what, ": expected [...,6] boxes, got ", boxes.sizes());
  TORCH_CHECK(boxes.is_floating_point(), what, ": boxes must be floating point");
}

// Intersection and union volumes of every pair: [M,K] each.
std::pair<torch::Tensor, torch::Tensor> pairwise_intersection_union(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor lo = torch::max(a.slice(1, 0, 3).unsqueeze(1), b.slice(1, 0, 3).unsqueeze(0));
  const torch::Tensor hi = torch::min(a.slice(1, 3, 6).unsqueeze(1), b.slice(1, 3, 6).unsqueeze(0));
  const torch::Tensor inter = (hi - lo).clamp_min(0).prod(-1);
  const torch::Tensor uni = box_volume(a).unsqueeze(1) + box_volume(b).unsqueeze(0) - inter;
  return {inter, uni};
}

}  // namespace

torch::Tensor boxes_from_centre_size(const torch::Tensor& centre, const torch::Tensor& size_raw) {
  TORCH_CHECK(centre.size(-1) == 3 && size_raw.sizes() == centre.sizes(),
              "boxes_from_centre_size: centre and size_raw must both be [...,3], got ", centre.sizes(), " and ",
              size_raw.sizes());
  const torch::Tensor half = 0.5 * torch::softplus(size_raw);
  return torch::cat({centre - half, centre + half}, -1);
}

std::pair<torch::Tensor, torch::Tensor> centre_size_from_boxes(const torch::Tensor& boxes) {
  check_boxes(boxes, "centre_size_from_boxes");
  const torch::Tensor lo = boxes.slice(-1, 0, 3), hi = boxes.slice(-1, 3, 6);
  const torch::Tensor size = (hi - lo).clamp_min(1e-6);
  // log(exp(s) - 1) = s + log(1 - exp(-s)), stable for large s.
  return {0.5 * (lo + hi), size + torch::log(-torch::expm1(-size))};
}

torch::Tensor box_volume(const torch::Tensor& boxes) {
  check_boxes(boxes, "box_volume");
  return (boxes.slice(-1, 3, 6) - boxes.slice(-1, 0, 3)).clamp_min(0).prod(-1);
}

torch::Tensor box_iou_pairwise(const torch::Tensor& a, const torch::Tensor& b) {
  check_boxes(a, "box_iou_pairwise: a");
  check_boxes(b, "box_iou_pairwise: b");
  auto [inter, uni] = pairwise_intersection_union(a, b);
  return inter / uni.clamp_min(kBoxEps);
}

torch::Tensor box_giou_pairwise(const torch::Tensor& a, const torch::Tensor& b) {
  check_boxes(a, "box_giou_pairwise: a");
  check_boxes(b, "box_giou_pairwise: b");
  auto [inter, uni] = pairwise_intersection_union(a, b);
  const torch::Tensor lo = torch::min(a.slice(1, 0, 3).unsqueeze(1), b.slice(1, 0, 3).unsqueeze(0));
  const torch::Tensor hi = torch::max(a.slice(1, 3, 6).unsqueeze(1), b.slice(1, 3, 6).unsqueeze(0));
  const torch::Tensor enclosing = (hi - lo).clamp_min(0).prod(-1);
  return inter / uni.clamp_min(kBoxEps) - (enclosing - uni) / enclosing.clamp_min(kBoxEps);
}

torch::Tensor box_l1_pairwise(const torch::Tensor& a, const torch::Tensor& b) {
  check_boxes(a, "box_l1_pairwise: a");
  check_boxes(b, "box_l1_pairwise: b");
  return (a.unsqueeze(1) - b.unsqueeze(0)).abs().sum(-1);
}

}  // namespace higs
