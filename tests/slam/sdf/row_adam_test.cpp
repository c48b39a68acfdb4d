// RowAdam: the dense update equals torch::optim::Adam's; a lazy row follows
// the Adam trajectory of the steps that touched it and stands still
// otherwise; results do not depend on the thread count.
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/optim/adam.h>

#include "slam/sdf/row_adam.h"

namespace higs {
namespace {

// Gradient of step s: row r gets a deterministic value, or zero where
// `untouched(s, r)`.
torch::Tensor step_gradient(int s, int64_t rows, int64_t width, bool sparse_rows, torch::Dtype dtype) {
  auto g = torch::sin(torch::arange(rows * width, dtype).reshape({rows, width}) * 0.37 + double(s));
  if (sparse_rows) {
    auto keep = (torch::arange(rows) % 3 == s % 3).to(dtype).unsqueeze(1);
    g = g * keep;
  }
  return g;
}

TEST(RowAdam, DenseGroupMatchesTorchAdam) {
  const int64_t rows = 37, width = 5;
  auto a = torch::randn({rows, width}, torch::kFloat64).set_requires_grad(true);
  auto b = a.detach().clone().set_requires_grad(true);
  torch::optim::Adam ref({b}, torch::optim::AdamOptions(0.05));
  RowAdam ours({RowAdamGroup{{a}, 0.05, false}});
  for (int s = 0; s < 12; ++s) {
    // Zero rows too: dense Adam still moves them (momentum), and so must the dense group.
    const auto g = step_gradient(s, rows, width, true, torch::kFloat64);
    a.mutable_grad() = g.clone();
    b.mutable_grad() = g.clone();
    ours.step();
    ref.step();
  }
  EXPECT_TRUE(torch::allclose(a, b, 1e-12, 1e-12)) << (a - b).abs().max().item<double>();
  EXPECT_EQ(ours.rows_updated_last_step(), rows);
}

// Grid regions no ray reached: a dense group skips the chunks that never had
// a gradient, which must not change anything (their update is exactly zero).
TEST(RowAdam, DenseGroupSkipsNeverTouchedChunksExactly) {
  const int64_t rows = 5000, width = 4;
  auto a = torch::randn({rows, width}, torch::kFloat64).set_requires_grad(true);
  const auto start = a.detach().clone();
  auto b = a.detach().clone().set_requires_grad(true);
  torch::optim::Adam ref({b}, torch::optim::AdamOptions(0.05));
  RowAdam ours({RowAdamGroup{{a}, 0.05, false}});
  for (int s = 0; s < 10; ++s) {
    // Rows [0, 1000) in the first steps, rows [3000, 5000) later; rows
    // [1000, 3000) never.
    auto g = torch::zeros({rows, width}, torch::kFloat64);
    const auto rows_hit = s < 5 ? g.slice(0, 0, 1000) : g.slice(0, 3000, rows);
    rows_hit.copy_(step_gradient(s, rows_hit.size(0), width, false, torch::kFloat64));
    a.mutable_grad() = g.clone();
    b.mutable_grad() = g.clone();
    ours.step();
    ref.step();
  }
  EXPECT_TRUE(torch::allclose(a, b, 1e-12, 1e-12)) << (a - b).abs().max().item<double>();
  EXPECT_TRUE(torch::equal(a.detach().slice(0, 1024, 2816), start.slice(0, 1024, 2816)));
  EXPECT_LT(ours.rows_updated_last_step(), rows);
  EXPECT_GT(ours.rows_updated_last_step(), 3000);
}

TEST(RowAdam, LazyRowFollowsAdamOverItsOwnSteps) {
  const int64_t rows = 30, width = 4;
  auto a = torch::randn({rows, width}, torch::kFloat64).set_requires_grad(true);
  const auto start = a.detach().clone();
  RowAdam ours({RowAdamGroup{{a}, 0.05, true}});
  std::vector<torch::Tensor> grads;
  for (int s = 0; s < 9; ++s) {
    grads.push_back(step_gradient(s, rows, width, true, torch::kFloat64));
    a.mutable_grad() = grads.back().clone();
    ours.step();
    EXPECT_EQ(ours.rows_updated_last_step(), rows / 3);  // exactly the rows with a gradient
  }
  // Row r was touched at steps s with s % 3 == r % 3: a dense Adam fed only
  // those gradients gives the same row.
  for (int64_t r = 0; r < 3; ++r) {
    auto b = start.slice(0, r, r + 1).clone().set_requires_grad(true);
    torch::optim::Adam ref({b}, torch::optim::AdamOptions(0.05));
    for (int s = 0; s < 9; ++s) {
      if (s % 3 != r % 3) continue;
      b.mutable_grad() = grads[size_t(s)].slice(0, r, r + 1).clone();
      ref.step();
    }
    EXPECT_TRUE(torch::allclose(a.detach().slice(0, r, r + 1), b.detach(), 1e-12, 1e-12)) << "row " << r;
  }
  // A row never touched has not moved.
  auto c = torch::randn({4, 2}, torch::kFloat64).set_requires_grad(true);
  const auto c0 = c.detach().clone();
  RowAdam idle({RowAdamGroup{{c}, 0.05, true}});
  c.mutable_grad() = torch::zeros_like(c);
  idle.step();
  EXPECT_TRUE(torch::equal(c.detach(), c0));
  EXPECT_EQ(idle.rows_updated_last_step(), 0);
}

TEST(RowAdam, SameResultForOneAndTwoThreads) {
  const int64_t rows = 20000, width = 4;  // several parallel tasks
  const int threads = at::get_num_threads();
  std::vector<torch::Tensor> out;
  for (int t : {1, 2}) {
    at::set_num_threads(t);
    torch::manual_seed(3);
    auto a = torch::randn({rows, width}).set_requires_grad(true);
    RowAdam opt({RowAdamGroup{{a}, 0.01, true}});
    for (int s = 0; s < 4; ++s) {
      a.mutable_grad() = step_gradient(s, rows, width, true, torch::kFloat32);
      opt.step();
    }
    out.push_back(a.detach().clone());
  }
  at::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(out[0], out[1]));
}

TEST(RowAdam, GradientsAreClearedAndStateIsNotSerialisable) {
  auto a = torch::ones({3, 2}).set_requires_grad(true);
  RowAdam opt({RowAdamGroup{{a}, 0.1, true}});
  (a * a).sum().backward();
  ASSERT_TRUE(a.grad().defined());
  opt.step();
  opt.clear_gradients();
  EXPECT_FALSE(a.grad().defined());
  opt.step();  // no gradient: nothing to do
  EXPECT_EQ(opt.rows_updated_last_step(), 0);
  torch::serialize::OutputArchive archive;
  EXPECT_THROW(opt.save(archive), std::exception);
}

}  // namespace
}  // namespace higs
