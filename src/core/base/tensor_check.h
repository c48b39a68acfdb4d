// One checking helper for every public tensor entry point.
#pragma once
#include <torch/types.h>

#include <initializer_list>
#include <string>

namespace higs {

// Checks rank and the sizes that are >= 0 in `shape` (-1 = any size), and
// the dtype. `name` appears in the error message.
// Example: check_tensor(points, "points", {-1, 3}, torch::kFloat32);
void check_tensor(const torch::Tensor& t, const char* name,
                  std::initializer_list<int64_t> shape,
                  c10::optional<torch::ScalarType> dtype = c10::nullopt);

// As check_tensor, and all elements finite (costs one reduction).
void check_finite(const torch::Tensor& t, const char* name);

std::string shape_string(const torch::Tensor& t);

}  // namespace higs
