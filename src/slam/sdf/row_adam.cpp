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
// Dense groups skip chunks of this many elements until their first non-zero
// gradient (see update_rows).
constexpr int64_t kDenseChunk = 1024;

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
//
// Dense groups skip the chunks (kDenseChunk elements) that never had a
// non-zero gradient: their moments are still zero, and Adam's update of an
// element with m = v = g = 0 is exactly zero (m and v stay 0, p moves by
// 0 / (0 + eps)), so skipping them is bit-identical to updating them; it
// saves the memory traffic of grid regions no ray has reached. `live` holds
// one flag per chunk, set for good at its first non-zero gradient.
template <typename T>
int64_t update_rows(torch::Tensor& param, const torch::Tensor& grad, torch::Tensor& m, torch::Tensor& v,
                    std::vector<int64_t>* row_steps, std::vector<uint8_t>& live, int64_t step,
                    const AdamConstants& k) {
  const int64_t rows = param.dim() == 0 ? 1 : param.size(0);
  const int64_t width = rows == 0 ? 0 : param.numel() / rows;
  T* p = param.data_ptr<T>();
  T* mp = m.data_ptr<T>();
  T* vp = v.data_ptr<T>();
  const T* gp = grad.data_ptr<T>();
  if (!row_steps) {
    const StepScale scale(k, step);
    const int64_t n = rows * width;
    const int64_t chunks = (n + kDenseChunk - 1) / kDenseChunk;
    live.resize(size_t(chunks), 0);
    std::atomic<int64_t> updated{0};
    // Tasks over whole chunks: each flag is read and written by one thread.
    at::parallel_for(0, chunks, kElementsPerTask / kDenseChunk, [&](int64_t k0, int64_t k1) {
      int64_t local = 0;
      for (int64_t chunk = k0; chunk < k1; ++chunk) {
        const int64_t c0 = chunk * kDenseChunk, c1 = std::min(n, c0 + kDenseChunk);
        uint8_t& is_live = live[size_t(chunk)];
        for (int64_t e = c0; e < c1 && !is_live; ++e) is_live = gp[e] != T(0);
        if (!is_live) continue;
        adam_row<T>(p + c0, mp + c0, vp + c0, gp + c0, c1 - c0, k, scale);
        local += c1 - c0;
      }
      updated += local;
    });
    return width == 0 ? 0 : updated.load() / width;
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
        rows_updated_ += update_rows<scalar_t>(param, grad, s.m, s.v, lazy_[gi] ? &s.row_steps : nullptr,
                                               s.live_chunks, s.steps, k);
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
