// Adam over feature grids, fused into one parallel pass per parameter, with
// an optional "lazy" mode that updates only the rows a step touched (as
// TensorFlow's LazyAdam and PyTorch's SparseAdam do for embedding tables).
//
// Why: torch::optim::Adam runs about ten full-tensor passes (each its own
// parallel region) over every vertex each step; here each element is read
// and written once. A mapping batch of 27k samples also touches only a few
// thousand of a dense grid's vertices, and a few hundred of a sparse VL
// level's 64-wide rows: a lazy group skips the rows whose gradient is
// exactly zero and leaves their moments as they are.
//
// Lazy rows differ from dense Adam, written down here because it changes
// results: dense Adam keeps moving a row that got no gradient (its first
// moment decays, so p -= lr m_hat / (sqrt(v_hat) + eps) is not zero), and
// decays its moments. A lazy row stands still until it is touched again, and
// then continues with its own step count t_r (bias corrections 1 - beta^t_r
// per row), i.e. it follows exactly the Adam trajectory of the steps that
// touched it. On the SDF grid of the demo room that cost 0.2 cm of
// Chamfer-L1 (2.29 -> 2.49 cm; a global step count for the bias corrections,
// as SparseAdam keeps, was worse: 2.54 cm): free-space vertices seen by few
// batches no longer drift on their momentum towards larger distances, so
// spurious zero crossings stay. Dense groups get Adam's ordinary update of
// every element (skipping, bit-identically, the chunks of elements that never
// had a non-zero gradient: their update is exactly zero).
//
// The update of an element (Kingma & Ba 2015, Alg. 1, as torch::optim::Adam
// writes it, no weight decay, no AMSGrad):
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p -= (lr / (1 - b1^t)) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
// Rows are split over threads; each row is written by one thread, so the
// result does not depend on the thread count.
#pragma once
#include <torch/optim/optimizer.h>

#include <memory>
#include <unordered_map>
#include <vector>

namespace higs {

struct RowAdamGroup {
  std::vector<torch::Tensor> params;  // rows along dim 0 (a 1-D tensor: rows of one element)
  double learning_rate = 1e-3;
  bool lazy = false;  // true: rows with an all-zero gradient are skipped (see above)
};

// Group options are torch::optim::AdamOptions, so code that sets an Adam
// group's learning rate (e.g. a decay schedule) works unchanged; betas and
// eps come from them too. Not serialisable (mapping keeps no optimiser
// checkpoints): save() and load() throw.
class RowAdam : public torch::optim::Optimizer {
 public:
  explicit RowAdam(std::vector<RowAdamGroup> groups, double beta1 = 0.9, double beta2 = 0.999,
                   double eps = 1e-8);

  torch::Tensor step(LossClosure closure = nullptr) override;
  void save(torch::serialize::OutputArchive& archive) const override;
  void load(torch::serialize::InputArchive& archive) override;

  // Drops every gradient (set to undefined), so the next backward pass hands
  // its gradient tensor over instead of adding it to a zeroed one.
  void clear_gradients();

  // Rows updated by the last step, summed over parameters (for logs and
  // tests); for dense groups, the rows of chunks that have had a gradient.
  int64_t rows_updated_last_step() const { return rows_updated_; }

 private:
  struct State {
    torch::Tensor m, v;
    std::vector<int64_t> row_steps;  // lazy: one step count per row
    int64_t steps = 0;               // dense: one step count
    std::vector<uint8_t> live_chunks;  // dense: chunks that had a non-zero gradient
  };

  std::vector<bool> lazy_;  // per param group
  std::unordered_map<const void*, State> state_by_param_;
  int64_t rows_updated_ = 0;
};

}  // namespace higs
