#include "slam/semantics/vl_loss.h"

#include "core/base/tensor_check.h"

namespace higs {

torch::Tensor cosine_similarity_rows(const torch::Tensor& pred, const torch::Tensor& target) {
  TORCH_CHECK(pred.dim() == 2 && pred.sizes() == target.sizes(),
              "cosine_similarity_rows: pred and target must be [M,D] of one shape, got ",
              shape_string(pred), " and ", shape_string(target));
  const auto pn = pred.norm(2, 1).clamp_min(1e-8);
  const auto tn = target.norm(2, 1).clamp_min(1e-8);
  return (pred * target).sum(1) / (pn * tn);
}

torch::Tensor cosine_feature_loss(const torch::Tensor& pred, const torch::Tensor& target) {
  if (pred.size(0) == 0) return (pred.sum() * 0).reshape({});
  return (1 - cosine_similarity_rows(pred, target)).mean();
}

}  // namespace higs
