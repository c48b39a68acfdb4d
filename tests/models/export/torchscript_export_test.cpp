#include "models/export/torchscript_export.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Parity bound of the issue: the exported module and the C++ model agree to 1e-5.
constexpr double kTol = 1e-5;

double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().max().item<double>();
}

// Features of the C++ model at world points (the fused query in the submap frame).
torch::Tensor cpp_features(SdfMap map, const torch::Tensor& points_world) {
  const Eigen::Matrix4d T = map.field()->T_world_submap().inverse();
  auto R = torch::empty({3, 3}, torch::kFloat64), t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  torch::NoGradGuard no_grad;
  return map.field()->grid()->query(
      torch::addmm(t.to(torch::kFloat32), points_world, R.to(torch::kFloat32).t()));
}

// Saves, reloads with torch::jit::load and returns the loaded module.
torch::jit::Module round_trip(SdfMap map, const std::string& name) {
  const std::string path = test::temp_dir(name) + "/map.pt";
  export_sdf_map(map, path);
  return torch::jit::load(path);
}

void expect_map_parity(SdfMap map, torch::jit::Module& m, const torch::Tensor& pts) {
  torch::NoGradGuard no_grad;
  const auto f_cpp = cpp_features(map, pts);
  const auto f_ts = m.get_method("features")({pts}).toTensor();
  const double df = max_abs_diff(f_cpp, f_ts);
  EXPECT_LT(df, kTol);
  const auto h_cpp = map.field()->forward(pts);
  const auto h_ts = m.forward({pts}).toTensor();
  const double dh = max_abs_diff(h_cpp, h_ts);
  EXPECT_LT(dh, kTol);
  std::printf("  %lld points: max |features diff| %.3g, max |sdf diff| %.3g\n",
              static_cast<long long>(pts.size(0)), df, dh);
  // Some probes must be outside (zero rows) and some inside, else the test says little.
  const auto zero_rows = (f_ts.abs().sum(1) == 0).sum().item<int64_t>();
  EXPECT_GT(zero_rows, 0);
  EXPECT_LT(zero_rows, pts.size(0) / 2);
}

TEST(TorchScriptExport, DenseMapMatchesSdfField) {
  SdfMap map = test::random_map(false, Eigen::Matrix4d::Identity(), 1);
  auto m = round_trip(map, "ts_dense");
  expect_map_parity(map, m, test::probe_points(map, 4000, 2));
}

TEST(TorchScriptExport, PosedMapAppliesWorldToSubmapTransform) {
  SdfMap map = test::random_map(false, test::tilted_pose(), 3);
  auto m = round_trip(map, "ts_posed");
  expect_map_parity(map, m, test::probe_points(map, 4000, 4));
}

TEST(TorchScriptExport, SparseLevelFeaturesMatchFusedQuery) {
  SdfMap map = test::random_map(true, test::tilted_pose(), 5);
  ASSERT_GT(map.field()->grid()->num_feature_rows(1), 0);
  ASSERT_LT(map.field()->grid()->num_feature_rows(1), map.field()->grid()->spec().num_vertices(1));
  auto m = round_trip(map, "ts_sparse");
  const auto pts = test::probe_points(map, 4000, 6);
  expect_map_parity(map, m, pts);
  // Points in cells without sparse features read zeros on the fine level.
  torch::NoGradGuard no_grad;
  const auto fine = m.get_method("features")({pts}).toTensor().slice(1, 4, 8);
  EXPECT_GT((fine.abs().sum(1) == 0).sum().item<int64_t>(), pts.size(0) / 10);
}

TEST(TorchScriptExport, SdfAndGradientMatchesSdfField) {
  SdfMap map = test::random_map(false, test::tilted_pose(), 7);
  auto m = round_trip(map, "ts_grad");
  const auto pts = test::probe_points(map, 2000, 8);
  const auto [h_cpp, g_cpp] = map.field()->sdf_and_gradient(pts);
  const auto out = m.get_method("sdf_and_gradient")({pts}).toTuple();
  EXPECT_LT(max_abs_diff(h_cpp, out->elements()[0].toTensor()), kTol);
  // Gradients scale with 1/voxel and the random weights, so compare relatively.
  const double scale = g_cpp.abs().max().item<double>();
  EXPECT_LT(max_abs_diff(g_cpp, out->elements()[1].toTensor()), kTol * std::max(1.0, scale));
}

TEST(TorchScriptExport, DecoderMatchesForEveryActivation) {
  for (const std::string act : {"relu", "softplus"}) {
    torch::manual_seed(11);
    SdfDecoderConfig c;
    c.activation = act;
    c.hidden_layers = 2;
    c.hidden_dim = 32;
    SdfDecoder decoder(c);
    const std::string path = test::temp_dir("ts_decoder_" + act) + "/decoder.pt";
    export_sdf_decoder(decoder, path);
    auto m = torch::jit::load(path);
    torch::NoGradGuard no_grad;
    const auto f = torch::randn({3000, 8});
    EXPECT_LT(max_abs_diff(decoder->forward(f), m.forward({f}).toTensor()), kTol) << act;
    EXPECT_EQ(m.attr("config").toStringRef(), c.to_json().dump());
  }
}

TEST(TorchScriptExport, WrongShapesFailClearly) {
  SdfMap map = test::random_map(false, Eigen::Matrix4d::Identity(), 9);
  auto m = make_torchscript_map(map);
  try {
    m.forward({torch::zeros({5, 2})});
    FAIL() << "expected an error";
  } catch (const std::exception& e) {  // torch::jit::JITException
    EXPECT_NE(std::string(e.what()).find("points must be [N,3]"), std::string::npos) << e.what();
  }
  auto d = m.attr("decoder").toModule();
  EXPECT_ANY_THROW(d.forward({torch::zeros({5, 7})}));
}

TEST(TorchScriptExport, ExportedTensorsAreCopies) {
  SdfMap map = test::random_map(false, Eigen::Matrix4d::Identity(), 10);
  auto m = make_torchscript_map(map);
  const auto pts = test::probe_points(map, 500, 12);
  torch::NoGradGuard no_grad;
  const auto before = m.forward({pts}).toTensor().clone();
  map.field()->grid()->level_features(1).add_(1.0);
  EXPECT_EQ(max_abs_diff(before, m.forward({pts}).toTensor()), 0.0);
  EXPECT_FALSE(m.attr("level1_features").toTensor().requires_grad());
}

}  // namespace
}  // namespace higs
