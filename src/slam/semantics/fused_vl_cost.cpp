#include "slam/semantics/fused_vl_cost.h"

#include <torch/csrc/autograd/custom_function.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// Carries the cost and its gradient, both computed by FusedVlCost's forward.
class FusedVlCostFunction : public torch::autograd::Function<FusedVlCostFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& features, const torch::Tensor& cost,
                               const torch::Tensor& gradient) {
    (void)features;
    ctx->save_for_backward({gradient});
    return cost.clone();
  }
  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const torch::Tensor& g = ctx->get_saved_variables()[0];
    return {g * grad_outputs[0].to(g.scalar_type()), torch::Tensor(), torch::Tensor()};
  }
};

// sum_j x[i,j] y[i,j] -> [M]
torch::Tensor row_dot(const torch::Tensor& x, const torch::Tensor& y) { return (x * y).sum(1); }

}  // namespace

FusedVlCost::FusedVlCost(const VlDecoderImpl& decoder, const torch::Tensor& target_table, int64_t precompute_rows) {
  const VlDecoderConfig& c = decoder.config();
  check_tensor(target_table, "FusedVlCost: target_table", {-1, c.output_dim});
  TORCH_CHECK(target_table.is_floating_point(), "FusedVlCost: target_table must be floating");
  if (!decoder.frozen()) {
    throw Error("FusedVlCost: the VL decoder's parameters require gradients (it must be frozen); "
                "use cosine_feature_loss(decoder(features), targets)");
  }
  torch::NoGradGuard no_grad;
  const auto dtype = target_table.scalar_type();
  const auto& layers = decoder.layers();
  for (size_t l = 0; l + 1 < layers.size(); ++l) {
    hidden_w_.push_back(layers[l]->weight.to(dtype).contiguous());
    hidden_b_.push_back(layers[l]->bias.to(dtype).contiguous());
  }
  input_dim_ = c.input_dim;
  skip_ = bool(decoder.skip());
  w_ = layers.back()->weight.to(dtype);  // [D,K]
  if (skip_) w_ = torch::cat({w_, decoder.skip()->weight.to(dtype)}, 1);
  w_ = w_.contiguous();
  b_ = layers.back()->bias.to(dtype).contiguous();    // [D]
  gram_ = w_.t().matmul(w_).contiguous();
  w_t_b_ = w_.t().matmul(b_);
  b_norm2_ = b_.to(torch::kFloat64).square().sum().item<double>();
  table_ = target_table.contiguous();
  if (table_.size(0) <= precompute_rows) table_w_ = table_.matmul(w_);
  table_b_ = table_.matmul(b_);
  table_norm_ = table_.norm(2, 1);
}

torch::Tensor FusedVlCost::operator()(const torch::Tensor& features, const torch::Tensor& rows) const {
  const auto dtype = gram_.scalar_type();
  check_tensor(features, "FusedVlCost: features", {-1, input_dim_}, dtype);
  check_tensor(rows, "FusedVlCost: rows", {features.size(0)}, torch::kInt64);
  const int64_t m = features.size(0);
  if (m == 0) return (features.sum() * 0).reshape({});
  TORCH_CHECK(rows.min().item<int64_t>() >= 0 && rows.max().item<int64_t>() < table_.size(0),
              "FusedVlCost: rows must index the ", table_.size(0), " rows of the target table");
  torch::Tensor cost, grad;
  {
    torch::NoGradGuard no_grad;
    // Hidden layers (ReLU); the activations are kept for the backward pass.
    std::vector<torch::Tensor> acts;
    torch::Tensor a = features.detach();
    for (size_t l = 0; l < hidden_w_.size(); ++l) {
      a = torch::addmm(hidden_b_[l], a, hidden_w_[l].t()).relu_();
      acts.push_back(a);
    }
    if (skip_) a = torch::cat({a, features.detach()}, 1);
    const torch::Tensor u = table_w_.defined() ? table_w_.index_select(0, rows)  // W^T y  [M,K]
                                               : table_.index_select(0, rows).matmul(w_);
    const torch::Tensor yb = table_b_.index_select(0, rows);       // b . y  [M]
    const torch::Tensor y_norm = table_norm_.index_select(0, rows).clamp_min(1e-8);
    const torch::Tensor ga_c = a.matmul(gram_).add_(w_t_b_);       // W^T W a + W^T b = W^T h  [M,K]
    const torch::Tensor dot = row_dot(a, u) + yb;                  // h . y
    // |h|^2 = a . (W^T W a + W^T b) + (W^T b) . a + |b|^2
    const torch::Tensor h_norm2 = (row_dot(a, ga_c) + a.matmul(w_t_b_) + b_norm2_).clamp_min(0);
    const torch::Tensor h_norm = h_norm2.sqrt();
    const torch::Tensor h_clamped = h_norm.clamp_min(1e-8);
    const torch::Tensor cos = dot / (h_clamped * y_norm);
    cost = (1 - cos).mean();
    // d cos / d a = W^T y / (|h| |y|) - cos W^T h / |h|^2, the second term
    // only where the norm's clamp passes the gradient (as clamp_min does).
    const torch::Tensor inv_hy = (h_clamped * y_norm).reciprocal();
    const torch::Tensor norm_term = torch::where(h_norm >= 1e-8, cos / h_norm2.clamp_min(1e-30), torch::zeros_like(cos));
    torch::Tensor g = (u * inv_hy.unsqueeze(1)).sub_(ga_c * norm_term.unsqueeze(1)).mul_(-1.0 / double(m));
    torch::Tensor g_skip;
    if (skip_) {
      g_skip = g.slice(1, g.size(1) - input_dim_);
      g = g.slice(1, 0, g.size(1) - input_dim_);
    }
    for (size_t l = hidden_w_.size(); l-- > 0;) {
      g = g.mul_(acts[l].gt(0).to(dtype)).matmul(hidden_w_[l]);
    }
    grad = skip_ ? g + g_skip : g;
  }
  return FusedVlCostFunction::apply(features, cost, grad);
}

}  // namespace higs
