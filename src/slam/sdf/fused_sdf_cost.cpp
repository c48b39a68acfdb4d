#include "slam/sdf/fused_sdf_cost.h"

#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/base/tensor_check.h"
#include "models/decoders/sdf_decoder.h"

namespace higs {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Points per task and per partial sum. Fixed, so the sums (and the costs)
// do not depend on the thread count.
constexpr int64_t kCostBlock = 1024;

// The cost constants, flat so they can sit in an autograd context.
struct CostConstants {
  double surface_weight, free_space_weight, truncation, beta, lower_bound, max_exponent;

  static CostConstants of(const SdfLossConfig& c) {
    return {c.surface_weight, c.free_space_weight, c.truncation_m, c.beta, c.lower_bound_m, c.max_exponent};
  }
  std::vector<double> pack() const {
    return {surface_weight, free_space_weight, truncation, beta, lower_bound, max_exponent};
  }
  static CostConstants unpack(const std::vector<double>& p) { return {p[0], p[1], p[2], p[3], p[4], p[5]}; }
};

// Cost c(h, b) of one sample (Eq. 4-7) and dc/dh; `near` says which term.
// Derivatives as autograd takes them through sdf_loss: |.|' = 0 at 0, clamp
// passes the gradient on its bound, torch::maximum splits it on ties.
template <typename T>
inline T sample_cost(T h, T b, const CostConstants& k, bool& near, T& slope) {
  near = b < T(k.truncation);
  if (near) {
    const T r = h - b;
    slope = T(k.surface_weight) * (r > T(0) ? T(1) : (r < T(0) ? T(-1) : T(0)));
    return T(k.surface_weight) * std::abs(r);
  }
  const T arg = T(k.beta) * (T(k.lower_bound) - h);
  const T e = std::exp(std::min(arg, T(k.max_exponent)));
  const T lo_raw = e - T(1), up_raw = h - b;
  const T lo = std::max(lo_raw, T(0)), up = std::max(up_raw, T(0));
  const T d_lo = (arg <= T(k.max_exponent) && lo_raw >= T(0)) ? -T(k.beta) * e : T(0);
  const T d_up = up_raw >= T(0) ? T(1) : T(0);
  const T d = lo > up ? d_lo : (up > lo ? d_up : T(0.5) * (d_lo + d_up));
  slope = T(k.free_space_weight) * d;
  return T(k.free_space_weight) * std::max(lo, up);
}

class FusedSdfCostFunction : public torch::autograd::Function<FusedSdfCostFunction> {
 public:
  // decoded: decode_sdf_mlp of the features with the input gradient (no
  // autograd inputs); constants: CostConstants::pack(). Returns [3] =
  // (total, near_surface, free_space).
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& features,
                               const torch::Tensor& bound, const std::vector<torch::Tensor>& decoded,
                               const std::vector<double>& constants) {
    const CostConstants k = CostConstants::unpack(constants);
    const torch::Tensor& sdf = decoded[0];
    torch::Tensor grad = decoded[1];  // dh/df, scaled in place to dc/df / M
    const int64_t m = features.size(0), din = features.size(1);
    torch::Tensor near = torch::empty({m}, features.options().dtype(torch::kBool));
    const int64_t blocks = (m + kCostBlock - 1) / kCostBlock;
    std::vector<double> near_sums(size_t(blocks), 0.0), free_sums(size_t(blocks), 0.0);
    AT_DISPATCH_FLOATING_TYPES(features.scalar_type(), "fused_sdf_cost", [&] {
      const scalar_t inv_m = scalar_t(1.0 / double(std::max<int64_t>(m, 1)));
      const scalar_t* h = sdf.data_ptr<scalar_t>();
      const scalar_t* b = bound.data_ptr<scalar_t>();
      scalar_t* g = grad.data_ptr<scalar_t>();
      bool* nr = near.data_ptr<bool>();
      at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
        for (int64_t blk = b0; blk < b1; ++blk) {
          double near_sum = 0, free_sum = 0;
          for (int64_t n = blk * kCostBlock, e = std::min(m, (blk + 1) * kCostBlock); n < e; ++n) {
            bool is_near = false;
            scalar_t slope = 0;
            const scalar_t c = sample_cost(h[n], b[n], k, is_near, slope);
            nr[n] = is_near;
            (is_near ? near_sum : free_sum) += double(c);
            const scalar_t s = slope * inv_m;
            for (int64_t i = 0; i < din; ++i) g[n * din + i] *= s;
          }
          near_sums[size_t(blk)] = near_sum;
          free_sums[size_t(blk)] = free_sum;
        }
      });
    });
    double near_total = 0, free_total = 0;
    for (int64_t blk = 0; blk < blocks; ++blk) {
      near_total += near_sums[size_t(blk)];
      free_total += free_sums[size_t(blk)];
    }
    const double inv_m = 1.0 / double(std::max<int64_t>(m, 1));
    near_total *= inv_m;
    free_total *= inv_m;
    ctx->save_for_backward({grad, near});
    return torch::tensor({near_total + free_total, near_total, free_total}, torch::TensorOptions().dtype(torch::kFloat64))
        .to(features.scalar_type());
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor& grad = saved[0];
    const torch::Tensor& near = saved[1];
    // d out / d f_n = G_n (total) + G_n (near term, near samples) + G_n (free term, the others).
    const torch::Tensor g = grad_outputs[0].to(grad.scalar_type());
    const torch::Tensor scale = torch::where(near, g[0] + g[1], g[0] + g[2]);
    return {grad * scale.unsqueeze(1), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

bool decoder_is_frozen(const SdfDecoderImpl& decoder) { return decoder.frozen(); }

SdfLossTerms fused_sdf_cost(const torch::Tensor& features, const torch::Tensor& bound,
                            const SdfDecoderImpl& decoder, const SdfLossConfig& config) {
  check_tensor(features, "fused_sdf_cost: features", {-1, decoder.config().input_dim});
  check_tensor(bound, "fused_sdf_cost: bound", {features.size(0)});
  TORCH_CHECK(decoder_is_frozen(decoder),
              "fused_sdf_cost: the decoder's parameters require gradients; use sdf_loss(decoder(features), ...)");
  const torch::Tensor f = features.contiguous();
  const DecodedSdf d = decode_sdf_mlp(f.detach(), decoder.mlp_layers(), true);
  const torch::Tensor out = FusedSdfCostFunction::apply(f, bound.to(f.scalar_type()).contiguous(),
                                                        std::vector<torch::Tensor>{d.sdf, d.input_gradient},
                                                        CostConstants::of(config).pack());
  SdfLossTerms terms;
  terms.total = out[0];
  terms.near_surface = out[1];
  terms.free_space = out[2];
  return terms;
}

}  // namespace higs
