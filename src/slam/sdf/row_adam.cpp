#include "slam/sdf/row_adam.h"

#include <ATen/Parallel.h>
#include <torch/optim/adam.h>

#include <atomic>
#include <cmath>

#include "core/base/error.h"

namespace higs {
namespace {

// About this many elements per parallel task (rows are short: 4 or 64).
constexpr int64_t kElementsPerTask = 16384;

struct AdamConstants {
  double lr, beta1, beta2, eps;
};

// Bias-corrected step size lr / (1 - b1^t) and sqrt(1 - b2^t) for step t.
struct StepScale {
  double step_size, bc2_sqrt;
  StepScale(const AdamConstants& k, int64_t t)
      : step_size(k.lr / (1.0 - std::pow(k.beta1, double(t)))),
        bc2_sqrt(std::sqrt(1.0 - std::pow(k.beta2, double(t)))) {}
};

// n elements; the pointers never alias (restrict lets the loop vectorise).
template <typename T>
inline void adam_row(T* __restrict p, T* __restrict m, T* __restrict v, const T* __restrict g, int64_t width,
                     const AdamConstants& k, const StepScale& sc) {
  const T b1 = T(k.beta1), b2 = T(k.beta2), a1 = T(1.0 - k.beta1), a2 = T(1.0 - k.beta2);
  const T step_size = T(sc.step_size), bc2 = T(sc.bc2_sqrt), eps = T(k.eps);
  for (int64_t j = 0; j < width; ++j) {
    m[j] = b1 * m[j] + a1 * g[j];
    v[j] = b2 * v[j] + a2 * (g[j] * g[j]);
    p[j] -= step_size * (m[j] / (std::sqrt(v[j]) / bc2 + eps));
  }
}

// row_steps null: dense, every element at step `step`. Else lazy: rows with
// an all-zero gradient are skipped, the others advance their own step count.
template <typename T>
int64_t update_rows(torch::Tensor& param, const torch::Tensor& grad, torch::Tensor& m, torch::Tensor& v,
                    std::vector<int64_t>* row_steps, int64_t step, const AdamConstants& k) {
  const int64_t rows = param.dim() == 0 ? 1 : param.size(0);
  const int64_t width = rows == 0 ? 0 : param.numel() / rows;
  T* p = param.data_ptr<T>();
  T* mp = m.data_ptr<T>();
  T* vp = v.data_ptr<T>();
  const T* gp = grad.data_ptr<T>();
  if (!row_steps) {
    // Every element: one flat loop over contiguous chunks.
    const StepScale scale(k, step);
    at::parallel_for(0, rows * width, kElementsPerTask, [&](int64_t e0, int64_t e1) {
      adam_row<T>(p + e0, mp + e0, vp + e0, gp + e0, e1 - e0, k, scale);
    });
    return rows;
  }
  std::atomic<int64_t> touched{0};
  const int64_t grain = std::max<int64_t>(1, kElementsPerTask / std::max<int64_t>(width, 1));
  at::parallel_for(0, rows, grain, [&](int64_t r0, int64_t r1) {
    int64_t local = 0;
    for (int64_t r = r0; r < r1; ++r) {
      const int64_t o = r * width;
      bool any = false;
      for (int64_t j = 0; j < width && !any; ++j) any = gp[o + j] != T(0);
      if (!any) continue;
      adam_row<T>(p + o, mp + o, vp + o, gp + o, width, k, StepScale(k, ++(*row_steps)[size_t(r)]));
      ++local;
    }
    touched += local;
  });
  return touched.load();
}

}  // namespace

RowAdam::RowAdam(std::vector<RowAdamGroup> groups, double beta1, double beta2, double eps)
    : torch::optim::Optimizer(std::vector<torch::optim::OptimizerParamGroup>{},
                              std::make_unique<torch::optim::AdamOptions>(1e-3)) {
  for (RowAdamGroup& g : groups) {
    auto options = std::make_unique<torch::optim::AdamOptions>(g.learning_rate);
    options->betas({beta1, beta2}).eps(eps);
    add_param_group(torch::optim::OptimizerParamGroup(std::move(g.params), std::move(options)));
    lazy_.push_back(g.lazy);
  }
}

torch::Tensor RowAdam::step(LossClosure closure) {
  torch::NoGradGuard no_grad;
  torch::Tensor loss;
  if (closure) {
    torch::AutoGradMode enable_grad(true);
    loss = closure();
  }
  rows_updated_ = 0;
  for (size_t gi = 0; gi < param_groups().size(); ++gi) {
    auto& group = param_groups()[gi];
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    TORCH_CHECK(o.weight_decay() == 0.0 && !o.amsgrad(), "RowAdam: weight decay and AMSGrad are not supported");
    const AdamConstants k{o.lr(), std::get<0>(o.betas()), std::get<1>(o.betas()), o.eps()};
    for (torch::Tensor& param : group.params()) {
      if (!param.grad().defined()) continue;
      TORCH_CHECK(param.is_contiguous() && param.device().is_cpu(),
                  "RowAdam: parameters must be contiguous CPU tensors");
      const torch::Tensor grad = param.grad().contiguous();
      TORCH_CHECK(grad.sizes() == param.sizes() && grad.scalar_type() == param.scalar_type(),
                  "RowAdam: gradient and parameter differ in shape or dtype");
      State& s = state_by_param_[param.unsafeGetTensorImpl()];
      if (!s.m.defined() || s.m.sizes() != param.sizes()) {
        // A parameter replaced by one of another shape (a grown grid) starts afresh.
        s = State{};
        s.m = torch::zeros_like(param);
        s.v = torch::zeros_like(param);
        s.row_steps.assign(size_t(param.dim() == 0 ? 1 : param.size(0)), 0);
      }
      ++s.steps;
      AT_DISPATCH_FLOATING_TYPES(param.scalar_type(), "row_adam", [&] {
        rows_updated_ += update_rows<scalar_t>(param, grad, s.m, s.v, lazy_[gi] ? &s.row_steps : nullptr, s.steps, k);
      });
    }
  }
  return loss;
}

void RowAdam::clear_gradients() {
  for (auto& group : param_groups()) {
    for (torch::Tensor& p : group.params()) {
      if (p.grad().defined()) p.mutable_grad().reset();
    }
  }
}

void RowAdam::save(torch::serialize::OutputArchive&) const {
  throw Error("RowAdam: the optimiser state is not serialisable");
}

void RowAdam::load(torch::serialize::InputArchive&) {
  throw Error("RowAdam: the optimiser state is not serialisable");
}

}  // namespace higs
