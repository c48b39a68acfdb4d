#include "core/base/tensor_check.h"

#include <sstream>

namespace higs {

std::string shape_string(const torch::Tensor& t) {
  if (!t.defined()) return "undefined";
  std::ostringstream s;
  s << t.sizes() << " " << t.dtype();
  return s.str();
}

void check_tensor(const torch::Tensor& t, const char* name,
                  std::initializer_list<int64_t> shape,
                  c10::optional<torch::ScalarType> dtype) {
  TORCH_CHECK(t.defined(), name, ": tensor is undefined");
  bool ok = t.dim() == static_cast<int64_t>(shape.size());
  int64_t d = 0;
  for (int64_t s : shape) {
    if (ok && s >= 0 && t.size(d) != s) ok = false;
    ++d;
  }
  if (!ok) {
    std::ostringstream want;
    want << "[";
    d = 0;
    for (int64_t s : shape) want << (d++ ? "," : "") << (s < 0 ? std::string("*") : std::to_string(s));
    want << "]";
    TORCH_CHECK(false, name, ": expected shape ", want.str(), ", got ", shape_string(t));
  }
  if (dtype) {
    TORCH_CHECK(t.scalar_type() == *dtype, name, ": expected dtype ", *dtype, ", got ",
                t.scalar_type());
  }
}

void check_finite(const torch::Tensor& t, const char* name) {
  TORCH_CHECK(t.defined(), name, ": tensor is undefined");
  if (t.is_floating_point() && t.numel() > 0) {
    TORCH_CHECK(torch::isfinite(t).all().item<bool>(), name, ": contains NaN or Inf");
  }
}

}  // namespace higs
