// The fused SDF cost (decoder + Eq. 4-7 in one op) against the autograd path
// sdf_loss(decoder(f), b): values and feature gradients in double precision
// for several decoder shapes, finite differences, the grid query feeding it,
// thread-count independence and its input checks.
#include "slam/sdf/fused_sdf_cost.h"

#include <gtest/gtest.h>

#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"
#include "support/test_decoders.h"

namespace higs {
namespace {

SdfDecoder frozen_decoder(int hidden_layers, const std::string& activation, torch::Dtype dtype) {
  return test::random_sdf_decoder(hidden_layers, activation, dtype, true);
}

// Features spread so that the decoded distances fall in every regime of the
// cost: near the surface, below the lower bound, above the upper bound and
// between the bounds (no cost).
struct Batch {
  torch::Tensor features, bound;
};
Batch random_batch(int64_t m, torch::Dtype dtype, double scale = 4.0) {
  Batch b;
  b.features = (torch::randn({m, 8}, torch::kFloat64) * scale).to(dtype);
  b.bound = (torch::rand({m}, torch::kFloat64) * 2.2 - 0.2).to(dtype);
  return b;
}

struct Costs {
  torch::Tensor total, near, free, grad;
};

// Backward of a mix of the three terms, so the backward's split of the
// gradient by term is checked too.
template <class Fn>
Costs run(Fn&& cost, const Batch& b) {
  torch::Tensor f = b.features.clone().requires_grad_(true);
  const SdfLossTerms t = cost(f, b.bound);
  (t.total + 0.3 * t.near_surface + 0.7 * t.free_space).backward();
  return {t.total.detach(), t.near_surface.detach(), t.free_space.detach(), f.grad()};
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(FusedSdfCost, MatchesTheAutogradPathInDouble) {
  torch::manual_seed(3);
  const SdfLossConfig c;
  struct Shape {
    int hidden_layers;
    const char* activation;
  };
  for (const Shape& s : {Shape{1, "relu"}, Shape{1, "softplus"}, Shape{2, "relu"}, Shape{0, "relu"}}) {
    SdfDecoder d = frozen_decoder(s.hidden_layers, s.activation, torch::kFloat64);
    const Batch b = random_batch(3000, torch::kFloat64);
    const Costs fused = run([&](const torch::Tensor& f, const torch::Tensor& bd) { return fused_sdf_cost(f, bd, *d, c); }, b);
    const Costs ref = run([&](const torch::Tensor& f, const torch::Tensor& bd) { return sdf_loss(d->forward(f), bd, c); }, b);
    const std::string what = std::to_string(s.hidden_layers) + " x " + s.activation;
    // Relative: a linear decoder sends some samples deep below the lower
    // bound, where the exponential cost reaches exp(max_exponent).
    auto tol = [](const torch::Tensor& r) { return 1e-12 * std::max(1.0, r.abs().max().item<double>()); };
    EXPECT_NEAR(fused.total.item<double>(), ref.total.item<double>(), tol(ref.total)) << what;
    EXPECT_NEAR(fused.near.item<double>(), ref.near.item<double>(), tol(ref.near)) << what;
    EXPECT_NEAR(fused.free.item<double>(), ref.free.item<double>(), tol(ref.free)) << what;
    EXPECT_LT(max_diff(fused.grad, ref.grad), tol(ref.grad)) << what;
    // Every regime occurred: near and free costs and some zero-cost free samples.
    EXPECT_GT(fused.near.item<double>(), 0.0) << what;
    EXPECT_GT(fused.free.item<double>(), 0.0) << what;
    EXPECT_GT((fused.grad.abs().sum(1) == 0).sum().item<int64_t>(), 0) << what;
  }
}

// float32, as mapping runs it: the shipped decoder's shape (8 -> 64 ReLU -> 1)
// takes a fixed-size vector kernel, other shapes the generic loop; both
// against the autograd path in double on the same weights.
TEST(FusedSdfCost, FloatKernelsMatchTheDoubleReference) {
  torch::manual_seed(4);
  const SdfLossConfig c;
  for (const char* activation : {"relu", "softplus"}) {
    SdfDecoder d = frozen_decoder(1, activation, torch::kFloat32);
    SdfDecoder d64 = frozen_decoder(1, activation, torch::kFloat32);
    for (size_t i = 0; i < d->parameters().size(); ++i) d64->parameters()[i].copy_(d->parameters()[i]);
    d64->to(torch::kFloat64);
    const Batch b = random_batch(5000, torch::kFloat32, 1.0);
    const Batch b64{b.features.to(torch::kFloat64), b.bound.to(torch::kFloat64)};
    const Costs fused = run([&](const torch::Tensor& f, const torch::Tensor& bd) { return fused_sdf_cost(f, bd, *d, c); }, b);
    const Costs ref = run([&](const torch::Tensor& f, const torch::Tensor& bd) { return sdf_loss(d64->forward(f), bd, c); }, b64);
    EXPECT_NEAR(fused.total.item<double>(), ref.total.item<double>(), 1e-5 * ref.total.item<double>()) << activation;
    EXPECT_NEAR(fused.near.item<double>(), ref.near.item<double>(), 1e-5 * ref.near.item<double>()) << activation;
    EXPECT_LT(max_diff(fused.grad.to(torch::kFloat64), ref.grad), 1e-5 * ref.grad.abs().max().item<double>()) << activation;
  }
}

TEST(FusedSdfCost, GradientMatchesFiniteDifferences) {
  torch::manual_seed(5);
  SdfDecoder d = frozen_decoder(1, "softplus", torch::kFloat64);  // smooth decoder
  SdfLossConfig c;
  // Mild features: costs of order 1, so that rounding in the differences
  // stays far below the tolerance.
  const Batch b = random_batch(40, torch::kFloat64, 0.5);
  const Costs an = run([&](const torch::Tensor& f, const torch::Tensor& bd) { return fused_sdf_cost(f, bd, *d, c); }, b);
  auto mixed = [&](const torch::Tensor& f) {
    torch::NoGradGuard g;
    const SdfLossTerms t = fused_sdf_cost(f, b.bound, *d, c);
    return (t.total + 0.3 * t.near_surface + 0.7 * t.free_space).item<double>();
  };
  torch::Tensor f = b.features.clone();
  double* fp = f.data_ptr<double>();
  const double eps = 1e-6;
  for (int64_t i = 0; i < f.numel(); ++i) {
    const double keep = fp[i];
    fp[i] = keep + eps;
    const double up = mixed(f);
    fp[i] = keep - eps;
    const double down = mixed(f);
    fp[i] = keep;
    EXPECT_NEAR(an.grad.view(-1)[i].item<double>(), (up - down) / (2 * eps), 1e-6) << "entry " << i;
  }
}

// Through the grid query in float32, as mapping runs it: the grid's feature
// gradients equal the autograd path's to float tolerance.
TEST(FusedSdfCost, GridGradientsMatchTheAutogradPath) {
  torch::manual_seed(7);
  GridSpec spec;
  spec.bounds_min = {0.0, 0.0, 0.0};
  spec.bounds_max = {2.0, 1.5, 1.0};
  spec.levels = {{0.5, 4, false}, {0.1, 4, false}};
  HierarchicalGrid grid(spec, GridInitConfig{"normal", 0.5, "normal", 0.5});
  SdfDecoder d = frozen_decoder(1, "relu", torch::kFloat32);
  const torch::Tensor pts = torch::rand({5000, 3}) * torch::tensor({2.0f, 1.5f, 1.0f});
  const torch::Tensor bound = torch::rand({5000}) * 2.0f - 0.2f;
  const SdfLossConfig c;
  auto grads = [&](bool fused) {
    for (auto& p : grid->parameters()) p.mutable_grad().reset();
    const torch::Tensor f = grid->query(pts);
    const SdfLossTerms t = fused ? fused_sdf_cost(f, bound, *d, c) : sdf_loss(d->forward(f), bound, c);
    t.total.backward();
    std::vector<torch::Tensor> g;
    for (auto& p : grid->parameters()) g.push_back(p.grad().clone());
    g.push_back(t.total.detach());
    return g;
  };
  const auto a = grads(true), r = grads(false);
  ASSERT_EQ(a.size(), r.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_LT(max_diff(a[i], r[i]), 1e-6 * std::max(1.0, r[i].abs().max().item<double>())) << "tensor " << i;
  }
  EXPECT_GT(a[1].abs().sum().item<double>(), 0.0);
}

TEST(FusedSdfCost, IdenticalForAnyThreadCount) {
  torch::manual_seed(9);
  SdfDecoder d = frozen_decoder(1, "relu", torch::kFloat32);
  const Batch b = random_batch(20000, torch::kFloat32);
  const SdfLossConfig c;
  auto fused = [&](const torch::Tensor& f, const torch::Tensor& bd) { return fused_sdf_cost(f, bd, *d, c); };
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);
  const Costs one = run(fused, b);
  torch::set_num_threads(std::max(2, threads));
  const Costs many = run(fused, b);
  torch::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(one.total, many.total));
  EXPECT_TRUE(torch::equal(one.grad, many.grad));
}

TEST(FusedSdfCost, RejectsATrainableDecoderAndBadShapes) {
  SdfDecoder trainable{SdfDecoderConfig{}};
  EXPECT_FALSE(decoder_is_frozen(*trainable));
  const SdfLossConfig c;
  EXPECT_THROW(fused_sdf_cost(torch::zeros({4, 8}), torch::zeros({4}), *trainable, c), c10::Error);
  SdfDecoder d = frozen_decoder(1, "relu", torch::kFloat32);
  EXPECT_TRUE(decoder_is_frozen(*d));
  EXPECT_THROW(fused_sdf_cost(torch::zeros({4, 7}), torch::zeros({4}), *d, c), std::exception);
  EXPECT_THROW(fused_sdf_cost(torch::zeros({4, 8}), torch::zeros({3}), *d, c), std::exception);
  const SdfLossTerms empty = fused_sdf_cost(torch::zeros({0, 8}), torch::zeros({0}), *d, c);
  EXPECT_EQ(empty.total.item<double>(), 0.0);
}

}  // namespace
}  // namespace higs
