// Rows scaled to unit length: x / max(|x|, 1e-8) per row. VL features are
// compared by direction (cosine similarity), so decoded fields, pooled
// clouds and targets are normalised this one way.
#pragma once
#include <torch/types.h>

namespace higs {

inline torch::Tensor unit_rows(const torch::Tensor& x) { return x / x.norm(2, 1, true).clamp_min(1e-8); }

}  // namespace higs
