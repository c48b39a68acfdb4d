// VL encoder: output rows and shapes, empty and degenerate levels, row
// relabelling, max pooling, gradients, the paper-size network, weight files
// and config errors.
#include "models/encoders/vl_encoder.h"

#include <gtest/gtest.h>

#include <torch/csrc/autograd/autograd.h>

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Points near a tilted plane in a 6x5x4 lattice (voxel 0.1 m) and a sparse
// level that allocates the 8 corners of every cell holding a point, rows in
// random order.
struct VleScene {
  Eigen::Vector3d bounds_min{-0.3, -0.2, 0.1};
  double voxel = 0.1;
  torch::Tensor points, residual, index;
  int64_t rows = 0;
};

VleScene vle_scene(int64_t n_points, int64_t feature_dim) {
  VleScene s;
  const torch::Tensor uv = torch::rand({n_points, 2}, torch::kFloat64);
  const torch::Tensor x = uv.select(1, 0) * 0.5 - 0.3;
  const torch::Tensor y = uv.select(1, 1) * 0.4 - 0.2;
  const torch::Tensor z = 0.2 + 0.3 * uv.select(1, 0) * uv.select(1, 1) +
                          0.01 * torch::randn({n_points}, torch::kFloat64);
  s.points = torch::stack({x, y, z.clamp(0.1, 0.4)}, 1).to(torch::kFloat32);
  s.residual = torch::randn({n_points, feature_dim});
  torch::Tensor used = torch::zeros({6, 5, 4}, torch::kBool);
  const torch::Tensor lo = torch::tensor({-0.3, -0.2, 0.1}, torch::kFloat64);
  const torch::Tensor cell = torch::floor((s.points.to(torch::kFloat64) - lo) / 0.1).to(torch::kInt64);
  const torch::Tensor c = torch::minimum(cell.clamp_min(0), torch::tensor({4, 3, 2}, torch::kInt64));
  for (int k = 0; k < 8; ++k) {
    const torch::Tensor v = c + torch::tensor({(k >> 2) & 1, (k >> 1) & 1, k & 1}, torch::kInt64);
    used.index_put_({v.select(1, 0), v.select(1, 1), v.select(1, 2)}, true);
  }
  s.rows = used.sum().item<int64_t>();
  s.index = torch::full({6, 5, 4}, -1, torch::kInt32);
  s.index.index_put_({used}, torch::randperm(s.rows, torch::kInt32));
  return s;
}

torch::Tensor vle_run_with(VlEncoder& e, const VleScene& s, const torch::Tensor& residual) {
  return e->forward(s.points, residual, s.index, s.rows, s.bounds_min, s.voxel);
}

torch::Tensor vle_run(VlEncoder& e, const VleScene& s) { return vle_run_with(e, s, s.residual); }

// A small network with a small input, so the tests stay fast on two cores.
VlEncoderConfig vle_small_config() {
  VlEncoderConfig c = VlEncoderConfig::cpu();
  c.feature_dim = 16;
  return c;
}

TEST(VlEncoder, PredictsOneFeatureRowPerAllocatedVertex) {
  torch::manual_seed(0);
  VlEncoder e(vle_small_config());
  const VleScene s = vle_scene(200, 16);
  ASSERT_GT(s.rows, 8);
  const torch::Tensor f = vle_run(e, s);
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{s.rows, 64}));
  EXPECT_TRUE(torch::isfinite(f).all().item<bool>());
  EXPECT_LT(f.abs().mean().item<float>(), 1.0f);  // output_scale keeps a fresh encoder small
  EXPECT_THROW(e->forward(s.points, s.residual, s.index, s.rows + 1, s.bounds_min, s.voxel), c10::Error);
  EXPECT_THROW(e->forward(s.points, s.residual.slice(1, 0, 8), s.index, s.rows, s.bounds_min, s.voxel),
               c10::Error);
  EXPECT_THROW(e->forward(s.points, s.residual, s.index.to(torch::kInt64), s.rows, s.bounds_min, s.voxel),
               c10::Error);
}

TEST(VlEncoder, HandlesEmptyLevelsAndLevelsWithoutPoints) {
  torch::manual_seed(1);
  VlEncoder e(vle_small_config());
  const VleScene s = vle_scene(50, 16);
  const torch::Tensor none = torch::full({6, 5, 4}, -1, torch::kInt32);
  EXPECT_EQ(e->forward(s.points, s.residual, none, 0, s.bounds_min, s.voxel).sizes(),
            (std::vector<int64_t>{0, 64}));
  // Allocated vertices but no points: every vertex starts from a zero feature.
  const torch::Tensor f = e->forward(torch::zeros({0, 3}), torch::zeros({0, 16}), s.index, s.rows,
                                     s.bounds_min, s.voxel);
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{s.rows, 64}));
  EXPECT_TRUE(torch::isfinite(f).all().item<bool>());
}

TEST(VlEncoder, RelabelledRowsPermuteTheOutputAndPointsOutsideAreIgnored) {
  torch::manual_seed(2);
  VlEncoder e(vle_small_config());
  e->eval();
  VleScene s = vle_scene(150, 16);
  const torch::Tensor f = vle_run(e, s);
  // Row r becomes row perm_inv[r]: F'[perm_inv[r]] = F[r].
  const torch::Tensor perm = torch::randperm(s.rows, torch::kInt64);
  const torch::Tensor perm_inv = torch::empty_like(perm).index_put_({perm}, torch::arange(s.rows));
  VleScene t = s;
  const torch::Tensor relabelled = perm_inv.index({s.index.to(torch::kInt64).clamp_min(0)}).to(torch::kInt32);
  t.index = torch::where(s.index.ge(0), relabelled, s.index);
  const torch::Tensor g = vle_run(e, t);
  EXPECT_LT((g.index_select(0, perm_inv) - f).abs().max().item<float>(), 1e-5f);
  // Points beyond the lattice and NaN points add nothing.
  VleScene u = s;
  u.points = torch::cat({s.points, torch::tensor({{5.0f, 0.0f, 0.2f}, {NAN, 0.0f, 0.2f}})});
  u.residual = torch::cat({s.residual, torch::randn({2, 16}) * 100});
  EXPECT_LT((vle_run(e, u) - f).abs().max().item<float>(), 1e-6f);
}

TEST(VlEncoder, MaxPoolingIgnoresDuplicatedPoints) {
  // Duplicating every point changes neither a per-vertex maximum nor a
  // weighted mean position; a sum pool would double.
  torch::manual_seed(3);
  VlEncoder e(vle_small_config());
  e->eval();
  VleScene s = vle_scene(120, 16);
  const torch::Tensor f = vle_run(e, s);
  VleScene d = s;
  d.points = torch::cat({s.points, s.points});
  d.residual = torch::cat({s.residual, s.residual});
  EXPECT_LT((vle_run(e, d) - f).abs().max().item<float>(), 1e-6f);
}

TEST(VlEncoder, TheInferencePathOnResidualPartsMatchesTheReference) {
  // forward_residual in inference (parts-wise first layer, folded
  // BatchNorm, raw max-pool) against forward on the formed residual with
  // autograd on (the training path), for a shared h row and per-point h.
  torch::manual_seed(7);
  VlEncoder e(vle_small_config());
  {  // BatchNorm statistics away from 0 / 1, as after training.
    torch::NoGradGuard no_grad;
    for (const auto& b : e->named_buffers()) {
      if (b.key().find("running_mean") != std::string::npos) b.value().normal_(0, 0.5);
      if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 2.0);
    }
  }
  e->eval();
  const VleScene s = vle_scene(300, 16);
  const torch::Tensor targets = torch::randn({300, 16}) * 2;
  // Per-point targets and the same targets as a table of 40 rows.
  const torch::Tensor table = torch::randn({40, 16}) * 2;
  const torch::Tensor table_rows = torch::randint(0, 40, {300}, torch::kInt64);
  const torch::Tensor per_point = table.index_select(0, table_rows);
  for (const torch::Tensor& h : {torch::randn({1, 16}), torch::randn({300, 16})}) {
    const torch::Tensor reference = vle_run_with(e, s, unit_residual(h, per_point));
    for (const bool as_table : {false, true}) {
      const torch::Tensor& y = as_table ? table : per_point;
      const torch::Tensor r = as_table ? table_rows : torch::Tensor();
      torch::Tensor fast;
      {
        torch::NoGradGuard no_grad;
        fast = e->forward_residual(s.points, h, y, r, s.index, s.rows, s.bounds_min, s.voxel);
      }
      ASSERT_EQ(fast.sizes(), reference.sizes());
      EXPECT_LT((fast - reference).abs().max().item<float>(), 1e-5f * (1 + reference.abs().max().item<float>()));
      // With a gradient to record, forward_residual is the reference itself.
      EXPECT_TRUE(torch::equal(e->forward_residual(s.points, h, y, r, s.index, s.rows, s.bounds_min, s.voxel),
                               reference));
    }
  }
  torch::NoGradGuard no_grad;
  EXPECT_THROW(e->forward_residual(s.points, torch::randn({2, 16}), per_point, {}, s.index, s.rows, s.bounds_min,
                                   s.voxel),
               c10::Error);
  EXPECT_THROW(e->forward_residual(s.points, torch::randn({1, 16}), table, table_rows + 1, s.index, s.rows,
                                   s.bounds_min, s.voxel),
               c10::Error);
  EXPECT_THROW(unit_residual(torch::randn({2, 16}), per_point), c10::Error);
}

TEST(VlEncoder, GradientsReachEveryParameter) {
  torch::manual_seed(4);
  VlEncoder e(vle_small_config());
  const VleScene s = vle_scene(200, 16);
  const torch::Tensor f = vle_run(e, s);
  (f * torch::randn_like(f)).sum().backward();
  for (const auto& p : e->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_TRUE(torch::isfinite(p.value().grad()).all().item<bool>()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
}

TEST(VlEncoder, ResidualGradientMatchesFiniteDifferences) {
  // Checks the max pool's gradient (scatter_reduce "amax") end to end, in
  // double precision and eval mode (fixed BatchNorm statistics).
  torch::manual_seed(7);
  VlEncoder e(vle_small_config());
  e->to(torch::kFloat64);
  e->eval();
  VleScene s = vle_scene(60, 16);
  s.residual = s.residual.to(torch::kFloat64).requires_grad_(true);
  const torch::Tensor w = torch::randn({s.rows, 64}, torch::kFloat64);
  auto loss = [&](const torch::Tensor& r) { return (vle_run_with(e, s, r) * w).sum(); };
  const torch::Tensor grad = torch::autograd::grad({loss(s.residual)}, {s.residual})[0];
  ASSERT_GT(grad.abs().sum().item<double>(), 0.0);
  torch::NoGradGuard no_grad;
  const double eps = 1e-6;
  for (int64_t i : {0, 7, 31, 59}) {
    for (int64_t d : {0, 5, 15}) {
      torch::Tensor plus = s.residual.detach().clone(), minus = plus.clone();
      plus[i][d] += eps;
      minus[i][d] -= eps;
      const double fd = (loss(plus) - loss(minus)).item<double>() / (2 * eps);
      EXPECT_NEAR(grad[i][d].item<double>(), fd, 1e-6 * std::max(1.0, std::abs(fd))) << i << "," << d;
    }
  }
}

TEST(VlEncoder, PaperSizeNetworkRunsOneTrainingStep) {
  torch::manual_seed(5);
  VlEncoder e;  // App. B.2: 6 x 512 point MLP, FPT 256, head 256 -> 64, input 768
  EXPECT_EQ(e->config().feature_dim, 768);
  const VleScene s = vle_scene(64, 768);
  const torch::Tensor f = vle_run(e, s);
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{s.rows, 64}));
  f.pow(2).sum().backward();
  for (const auto& p : e->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_TRUE(torch::isfinite(p.value().grad()).all().item<bool>()) << p.key();
  }
}

TEST(VlEncoder, WeightFilesRoundTrip) {
  const std::string dir = test::temp_dir("vl_encoder_files");
  torch::manual_seed(6);
  VlEncoderConfig c = vle_small_config();
  c.output_dim = 32;
  VlEncoder e(c);
  const VleScene s = vle_scene(100, 16);
  vle_run(e, s);  // a training step moves the BatchNorm running statistics
  e->eval();
  save_vl_encoder(dir + "/vl.pt", e);
  VlEncoder back = load_vl_encoder(dir + "/vl.pt");
  back->eval();
  EXPECT_EQ(back->config().to_json(), c.to_json());
  EXPECT_TRUE(torch::equal(vle_run(e, s), vle_run(back, s)));
  EXPECT_THROW(load_vl_encoder(dir + "/missing.pt"), Error);
}

TEST(VlEncoder, ConfigErrorsNameTheKey) {
  auto message = [](const Json& j) {
    try {
      VlEncoderConfig::from_json(j, "enc");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{"fpt", {{"heads", 7}}}}).find("enc.fpt.heads"), std::string::npos);
  EXPECT_NE(message({{"point_mlp_layerz", 2}}).find("enc.point_mlp_layerz"), std::string::npos);
  EXPECT_NE(message({{"output_scale", -1.0}}).find("enc.output_scale"), std::string::npos);
  EXPECT_NE(message({{"point_mlp_layers", 0}}).find("enc.point_mlp_layers"), std::string::npos);
  EXPECT_NE(message({{"feature_dim", "768"}}).find("enc.feature_dim"), std::string::npos);
  const VlEncoderConfig cpu = VlEncoderConfig::cpu();
  EXPECT_EQ(VlEncoderConfig::from_json(cpu.to_json(), "enc").to_json(), cpu.to_json());
  EXPECT_EQ(cpu.fpt.channels, 64);
  EXPECT_EQ(VlEncoderConfig().fpt.channels, 256);
}

}  // namespace
}  // namespace higs
