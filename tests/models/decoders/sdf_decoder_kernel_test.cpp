// The frozen-decoder kernel against the layer-by-layer decoder: values and
// input gradients (autograd) in double for several shapes, the float32
// fixed-size kernel against double, SdfDecoder::forward's no-gradient path,
// and thread-count independence.
#include "models/decoders/sdf_decoder_kernel.h"

#include <gtest/gtest.h>

#include "models/decoders/sdf_decoder.h"
#include "support/test_decoders.h"

namespace higs {
namespace {

SdfDecoder make_decoder(int hidden_layers, const std::string& activation, torch::Dtype dtype) {
  return test::random_sdf_decoder(hidden_layers, activation, dtype, false);
}

// Layer by layer through autograd: h and dh/df.
std::pair<torch::Tensor, torch::Tensor> reference(SdfDecoder& d, const torch::Tensor& f) {
  torch::Tensor x = f.clone().requires_grad_(true);
  torch::Tensor h = x;
  const auto& layers = d->layers();
  for (size_t i = 0; i < layers.size(); ++i) {
    torch::nn::Linear layer = layers[i];
    h = layer->forward(h);
    if (i + 1 == layers.size()) break;
    h = d->config().activation == "relu" ? torch::relu(h) : torch::softplus(h, d->config().softplus_beta);
  }
  h = h.squeeze(1);
  h.sum().backward();
  return {h.detach(), x.grad()};
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
}

TEST(SdfDecoderKernel, MatchesTheLayersInDouble) {
  torch::manual_seed(1);
  struct Shape {
    int hidden_layers;
    const char* activation;
  };
  for (const Shape& s : {Shape{1, "relu"}, Shape{1, "softplus"}, Shape{2, "relu"}, Shape{3, "softplus"}, Shape{0, "relu"}}) {
    SdfDecoder d = make_decoder(s.hidden_layers, s.activation, torch::kFloat64);
    const torch::Tensor f = torch::randn({2000, 8}, torch::kFloat64);
    const DecodedSdf k = decode_sdf_mlp(f, d->mlp_layers(), true);
    const auto ref = reference(d, f);
    const std::string what = std::to_string(s.hidden_layers) + " x " + s.activation;
    EXPECT_LT(max_diff(k.sdf, ref.first), 1e-12) << what;
    EXPECT_LT(max_diff(k.input_gradient, ref.second), 1e-12) << what;
    EXPECT_FALSE(decode_sdf_mlp(f, d->mlp_layers(), false).input_gradient.defined());
  }
}

// float32: the shipped shape (8 -> 64 ReLU -> 1) runs the fixed-size vector
// kernel, softplus the generic loop; both against double on the same weights.
TEST(SdfDecoderKernel, FloatKernelsMatchDouble) {
  torch::manual_seed(2);
  for (const char* activation : {"relu", "softplus"}) {
    SdfDecoder d = make_decoder(1, activation, torch::kFloat32);
    SdfMlpLayers l64 = d->mlp_layers();
    for (auto& w : l64.weight) w = w.detach().to(torch::kFloat64);
    for (auto& b : l64.bias) b = b.detach().to(torch::kFloat64);
    const torch::Tensor f = torch::randn({5001, 8});  // not a multiple of the task size
    const DecodedSdf k = decode_sdf_mlp(f, d->mlp_layers(), true);
    const DecodedSdf r = decode_sdf_mlp(f.to(torch::kFloat64), l64, true);
    EXPECT_LT(max_diff(k.sdf, r.sdf), 1e-5 * std::max(1.0, r.sdf.abs().max().item<double>())) << activation;
    EXPECT_LT(max_diff(k.input_gradient, r.input_gradient), 1e-5 * r.input_gradient.abs().max().item<double>())
        << activation;
  }
}

// SdfDecoder::forward takes the kernel when nothing records a gradient and
// the layers otherwise; both give the same distances.
TEST(SdfDecoderKernel, ForwardWithoutGradientUsesTheKernel) {
  torch::manual_seed(3);
  SdfDecoder d = make_decoder(1, "relu", torch::kFloat32);
  const torch::Tensor f = torch::randn({3000, 8});
  const torch::Tensor with_grad = d->forward(f);  // parameters require grad: layers
  EXPECT_TRUE(with_grad.requires_grad());
  torch::Tensor no_grad;
  {
    torch::NoGradGuard g;
    no_grad = d->forward(f);
  }
  EXPECT_FALSE(no_grad.requires_grad());
  EXPECT_LT(max_diff(no_grad, with_grad.detach()), 1e-5);
  EXPECT_TRUE(torch::equal(no_grad, decode_sdf_mlp(f, d->mlp_layers(), false).sdf));
  for (auto& p : d->parameters()) p.set_requires_grad(false);
  EXPECT_TRUE(torch::equal(d->forward(f), no_grad));  // frozen, plain features: the kernel
  const torch::Tensor x = f.clone().requires_grad_(true);
  const torch::Tensor h = d->forward(x);  // features need a gradient: the layers
  ASSERT_TRUE(h.requires_grad());
  h.sum().backward();
  EXPECT_LT(max_diff(x.grad(), decode_sdf_mlp(f, d->mlp_layers(), true).input_gradient), 1e-5);
}

TEST(SdfDecoderKernel, IdenticalForAnyThreadCount) {
  torch::manual_seed(4);
  SdfDecoder d = make_decoder(1, "relu", torch::kFloat32);
  const torch::Tensor f = torch::randn({20000, 8});
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);
  const DecodedSdf one = decode_sdf_mlp(f, d->mlp_layers(), true);
  torch::set_num_threads(std::max(2, threads));
  const DecodedSdf many = decode_sdf_mlp(f, d->mlp_layers(), true);
  torch::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(one.sdf, many.sdf));
  EXPECT_TRUE(torch::equal(one.input_gradient, many.input_gradient));
}

TEST(SdfDecoderKernel, RejectsBadInputs) {
  SdfDecoder d = make_decoder(1, "relu", torch::kFloat32);
  EXPECT_THROW(decode_sdf_mlp(torch::zeros({4, 7}), d->mlp_layers(), false), std::exception);
  EXPECT_THROW(decode_sdf_mlp(torch::zeros({4, 8}, torch::kInt32), d->mlp_layers(), false), std::exception);
  EXPECT_EQ(decode_sdf_mlp(torch::zeros({0, 8}), d->mlp_layers(), true).sdf.size(0), 0);
}

}  // namespace
}  // namespace higs
