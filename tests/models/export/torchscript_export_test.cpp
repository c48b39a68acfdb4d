#include "models/export/torchscript_export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <torch/script.h>

#include "core/base/error.h"
#include "core/map/map_file.h"
#include "models/fields/vl_field.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Parity bound of the issue: the exported module and the C++ model agree to 1e-5.
constexpr double kTol = 1e-5;

// NaN-aware: both tensors must mark the same entries NaN (answers outside
// the map); the difference is taken over the others.
double max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  const auto na = torch::isnan(a), nb = torch::isnan(b);
  if (!torch::equal(na, nb)) return std::numeric_limits<double>::infinity();
  if (a.numel() == 0) return 0.0;
  const auto d = (a.to(torch::kFloat64) - b.to(torch::kFloat64)).abs().masked_fill(na, 0.0);
  return d.max().item<double>();
}

// The C++ field's SDF with the exported map's rule applied: NaN outside
// every grid box and at non-finite points.
torch::Tensor marked_sdf(SdfMap map, const torch::Tensor& sdf, const torch::Tensor& pts) {
  return torch::where(map.fused()->inside_any(pts), sdf, torch::full_like(sdf, std::nanf("")));
}

// World points into the submap frame, as SdfField and VlField do (float32).
torch::Tensor cpp_to_submap(SdfMap map, const torch::Tensor& points_world) {
  const Eigen::Matrix4d T = map.field()->T_world_submap().inverse();
  auto R = torch::empty({3, 3}, torch::kFloat64), t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  return torch::addmm(t.to(torch::kFloat32), points_world, R.to(torch::kFloat32).t());
}

// Features of the C++ model at world points (the fused query in the submap frame).
torch::Tensor cpp_features(SdfMap map, const torch::Tensor& points_world) {
  torch::NoGradGuard no_grad;
  return map.field()->grid()->query(cpp_to_submap(map, points_world));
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
  const auto h_cpp = marked_sdf(map, map.field()->forward(pts), pts);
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
  auto [h_cpp, g_cpp] = map.field()->sdf_and_gradient(pts);
  const auto inside = map.fused()->inside_any(pts);
  h_cpp = marked_sdf(map, h_cpp, pts);
  g_cpp = torch::where(inside.unsqueeze(1), g_cpp, torch::zeros_like(g_cpp));
  const auto out = m.get_method("sdf_and_gradient")({pts}).toTuple();
  EXPECT_LT(max_abs_diff(h_cpp, out->elements()[0].toTensor()), kTol);
  ASSERT_GT(inside.logical_not().sum().item<int64_t>(), 0);  // some probes outside, marked
  // Gradients scale with 1/voxel and the random weights, so compare relatively.
  const double scale = g_cpp.abs().max().item<double>();
  EXPECT_LT(max_abs_diff(g_cpp, out->elements()[1].toTensor()), kTol * std::max(1.0, scale));
}

TEST(TorchScriptExport, AnswersOutsideTheMapAreMarked) {
  SdfMap map = test::random_map(false, test::tilted_pose(), 7);
  auto m = round_trip(map, "ts_outside");
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  const auto inside_point = test::probe_points(map, 200, 9).index({map.fused()->inside_any(test::probe_points(map, 200, 9))})[0];
  const auto pts = torch::stack({torch::tensor({1e6f, 1e6f, 1e6f}), torch::tensor({nan, 0.f, 0.f}),
                                 torch::tensor({inf, 0.f, 0.f}), inside_point});
  const auto out = m.get_method("sdf_and_gradient")({pts}).toTuple();
  const auto sdf = out->elements()[0].toTensor(), grad = out->elements()[1].toTensor();
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(std::isnan(sdf[i].item<float>())) << i;
    EXPECT_EQ(grad[i].abs().sum().item<float>(), 0.f) << i;
  }
  EXPECT_TRUE(std::isfinite(sdf[3].item<float>()));
  EXPECT_FALSE(m.get_method("observed")({pts}).toTensor()[0].item<bool>());
  EXPECT_FALSE(m.get_method("inside")({pts}).toTensor()[1].item<bool>());
  // Empty input: empty answers; float64 works; other dtypes raise a clear error.
  const auto empty = m.get_method("sdf_and_gradient")({torch::zeros({0, 3})}).toTuple();
  EXPECT_EQ(empty->elements()[0].toTensor().numel(), 0);
  EXPECT_EQ(empty->elements()[1].toTensor().sizes(), (std::vector<int64_t>{0, 3}));
  torch::NoGradGuard no_grad;
  EXPECT_EQ(m.forward({pts.to(torch::kFloat64)}).toTensor().size(0), 4);
  try {
    m.forward({pts.to(torch::kFloat16)});
    FAIL() << "float16 accepted";
  } catch (const std::exception& e) {  // torch::jit::JITException
    EXPECT_NE(std::string(e.what()).find("float32 or float64"), std::string::npos) << e.what();
  }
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

// --- Vision-language grids (vl_features, vl, vl_observed) ---

// As allocated_vl_grid in models/fields/vl_field_test.cpp (own name: unity builds).
HierarchicalGrid ts_vl_grid(const GridSpec& sdf_spec, const torch::Tensor& near) {
  GridSpec spec = sdf_spec;
  spec.levels = {{0.5, 64, true}, {0.1, 64, true}};
  HierarchicalGrid g(spec, GridInitConfig{"normal", 0.1, "normal", 0.1});
  g->allocate_near(near, 0.05);
  return g;
}

// Submap-frame points [N,3] float32 into the world frame of `T_world_submap`.
torch::Tensor ts_vl_to_world(const Eigen::Matrix4d& T_world_submap, const torch::Tensor& p) {
  auto R = torch::empty({3, 3}, torch::kFloat64), t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T_world_submap(i, j);
    t[i] = T_world_submap(i, 3);
  }
  return torch::addmm(t, p.to(torch::kFloat64), R.t()).to(torch::kFloat32);
}

// A random map (sparse fine SDF level, tilted pose) with a VL grid allocated
// around 10 random submap points; `near` returns those points.
SdfMap ts_vl_map(uint64_t seed, const Eigen::Matrix4d& T_world_submap, torch::Tensor* near = nullptr) {
  SdfMap map = test::random_map(true, T_world_submap, seed);
  const GridSpec& spec = map.field()->grid()->spec();
  const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()});
  const auto hi = torch::tensor({spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()});
  const auto seeds = (lo + torch::rand({10, 3}, torch::kFloat64) * (hi - lo)).to(torch::kFloat32);
  map.submaps[0].vl = ts_vl_grid(spec, seeds);
  if (near) *near = seeds;
  return map;
}

// World probes of a VL map: the SDF probes (in and 0.1 m around the box) and
// points scattered 0.05 m around the allocation seeds (mostly in VL cells).
torch::Tensor ts_vl_probes(SdfMap map, const torch::Tensor& near, uint64_t seed) {
  torch::manual_seed(seed);
  const auto around = near.repeat({60, 1}) + 0.05 * torch::randn({near.size(0) * 60, 3});
  return torch::cat({test::probe_points(map, 1500, seed + 1),
                     ts_vl_to_world(map.field()->T_world_submap(), around)});
}

VlDecoder ts_vl_decoder(uint64_t seed) {
  torch::manual_seed(seed);
  VlDecoder d;
  d->eval();
  return d;
}

struct TsVlOutputs {
  torch::Tensor features, vl, observed;
};

TsVlOutputs ts_vl_outputs(torch::jit::Module& m, const torch::Tensor& pts) {
  torch::NoGradGuard no_grad;
  return {m.get_method("vl_features")({pts}).toTensor(), m.get_method("vl")({pts}).toTensor(),
          m.get_method("vl_observed")({pts}).toTensor()};
}

TEST(TorchScriptExport, VlDecoderMatchesVlDecoder) {
  VlDecoder decoder = ts_vl_decoder(31);
  const std::string path = test::temp_dir("ts_vl_decoder") + "/vl_decoder.pt";
  export_vl_decoder(decoder, path);
  auto m = torch::jit::load(path);
  torch::NoGradGuard no_grad;
  const auto f = torch::randn({500, 128});
  const auto out = m.forward({f}).toTensor();
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{500, 768}));
  EXPECT_LT(max_abs_diff(decoder->forward(f), out), kTol);
  EXPECT_EQ(m.forward({torch::zeros({0, 128})}).toTensor().sizes(), (std::vector<int64_t>{0, 768}));
  EXPECT_EQ(m.attr("config").toStringRef(), decoder->config().to_json().dump());
  EXPECT_ANY_THROW(m.forward({torch::zeros({5, 64})}));
}

TEST(TorchScriptExport, VlDecoderWithLinearSkipMatchesVlDecoder) {
  torch::manual_seed(32);
  VlDecoderConfig c;
  c.linear_skip = true;
  VlDecoder decoder(c);
  decoder->eval();
  const std::string path = test::temp_dir("ts_vl_decoder_skip") + "/vl_decoder.pt";
  export_vl_decoder(decoder, path);
  auto m = torch::jit::load(path);
  torch::NoGradGuard no_grad;
  const auto f = torch::randn({300, 128});
  EXPECT_LT(max_abs_diff(decoder->forward(f), m.forward({f}).toTensor()), kTol);
  // The skip is part of the output: without it the MLP alone differs.
  torch::Tensor mlp = f;
  for (size_t i = 0; i < decoder->layers().size(); ++i) {
    torch::nn::Linear layer = decoder->layers()[i];
    mlp = layer->forward(mlp);
    if (i + 1 < decoder->layers().size()) mlp = torch::relu(mlp);
  }
  EXPECT_GT(max_abs_diff(mlp, m.forward({f}).toTensor()), 1e-2);
}

TEST(TorchScriptExport, VlMapMatchesVlField) {
  torch::Tensor near;
  SdfMap map = ts_vl_map(41, test::tilted_pose(), &near);
  VlDecoder decoder = ts_vl_decoder(42);
  map.vl_decoder_hash = module_content_hash(*decoder);
  const std::string path = test::temp_dir("ts_vl_map") + "/map.pt";
  export_sdf_map(map, path, decoder);
  auto loaded = torch::jit::load(path);
  auto built = make_torchscript_map(map, decoder);
  EXPECT_TRUE(loaded.attr("has_vl").toBool());
  const auto pts = ts_vl_probes(map, near, 43);
  expect_map_parity(map, loaded, pts);  // the SDF side is unchanged

  VlField field(map.submaps[0].vl, decoder, map.field()->T_world_submap());
  torch::NoGradGuard no_grad;
  const auto vl_cpp = field->features_no_grad(pts);
  const auto obs_cpp = field->observed(pts);
  const auto f_cpp = map.submaps[0].vl->query(cpp_to_submap(map, pts));
  const TsVlOutputs ts = ts_vl_outputs(loaded, pts);
  EXPECT_EQ(ts.vl.sizes(), (std::vector<int64_t>{pts.size(0), 768}));
  EXPECT_EQ(ts.features.sizes(), (std::vector<int64_t>{pts.size(0), 128}));
  const double dv = max_abs_diff(vl_cpp, ts.vl), df = max_abs_diff(f_cpp, ts.features);
  EXPECT_LT(dv, kTol);
  EXPECT_LT(df, kTol);
  EXPECT_TRUE(torch::equal(obs_cpp, ts.observed));
  // Enough of each kind of point: observed, in the box but unobserved, outside the box.
  const int64_t n_obs = obs_cpp.sum().item<int64_t>();
  const int64_t n_zero = (ts.features.abs().sum(1) == 0).sum().item<int64_t>();
  std::printf("  %lld points: %lld observed, %lld zero-feature rows; max |vl diff| %.3g, max |vl_features diff| %.3g\n",
              static_cast<long long>(pts.size(0)), static_cast<long long>(n_obs),
              static_cast<long long>(n_zero), dv, df);
  EXPECT_GT(n_obs, pts.size(0) / 10);
  EXPECT_GT(n_zero, pts.size(0) / 10);
  EXPECT_LT(n_obs + n_zero, pts.size(0));
  // Zero features decode to the decoder's bias path, as in VlField.
  const auto zero = decoder->forward(torch::zeros({1, 128}));
  const auto zero_unit = zero / zero.norm(2, 1, true).clamp_min(1e-8);
  const auto zero_rows = ts.features.abs().sum(1) == 0;
  EXPECT_LT(max_abs_diff(ts.vl.index({zero_rows}), zero_unit.expand({n_zero, 768})), kTol);
  // The in-memory module and the file give the same numbers.
  const TsVlOutputs mem = ts_vl_outputs(built, pts);
  EXPECT_TRUE(torch::equal(mem.vl, ts.vl));
  EXPECT_TRUE(torch::equal(mem.features, ts.features));
  EXPECT_TRUE(torch::equal(mem.observed, ts.observed));
  // Empty input, and the decoder submodule alone.
  const TsVlOutputs empty = ts_vl_outputs(loaded, torch::zeros({0, 3}));
  EXPECT_EQ(empty.vl.sizes(), (std::vector<int64_t>{0, 768}));
  EXPECT_EQ(empty.features.sizes(), (std::vector<int64_t>{0, 128}));
  EXPECT_EQ(empty.observed.sizes(), (std::vector<int64_t>{0}));
  EXPECT_EQ(empty.observed.scalar_type(), torch::kBool);
  auto d = loaded.attr("vl_decoder").toModule();
  EXPECT_LT(max_abs_diff(d.forward({f_cpp}).toTensor(), decoder->forward(f_cpp)), kTol);
}

TEST(TorchScriptExport, VlMapRefusesAnotherVlDecoderAndExportsWithoutOne) {
  SdfMap map = ts_vl_map(51, Eigen::Matrix4d::Identity());
  VlDecoder decoder = ts_vl_decoder(52), other = ts_vl_decoder(53);
  map.vl_decoder_hash = module_content_hash(*decoder);
  try {
    make_torchscript_map(map, other);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(map.vl_decoder_hash), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(module_content_hash(*other)), std::string::npos) << e.what();
  }
  EXPECT_TRUE(make_torchscript_map(map, other, true).attr("has_vl").toBool());
  // No VL decoder: the SDF export as before.
  auto plain = make_torchscript_map(map);
  EXPECT_FALSE(plain.attr("has_vl").toBool());
  EXPECT_FALSE(plain.find_method("vl").has_value());
  EXPECT_FALSE(plain.hasattr("vl_level0_features"));
  // A VL decoder for a map without VL grid, or of another width.
  const SdfMap no_vl = test::random_map(false, Eigen::Matrix4d::Identity(), 54);
  EXPECT_FALSE(make_torchscript_map(no_vl).attr("has_vl").toBool());
  EXPECT_THROW(make_torchscript_map(no_vl, decoder), Error);
  VlDecoderConfig narrow;
  narrow.input_dim = 64;
  EXPECT_THROW(make_torchscript_map(map, VlDecoder(narrow), true), Error);
}

// Identity pose: points exactly on VL vertices, on the last vertex and on the
// bounds give the same observed flags as VlField (cells are not clamped there).
TEST(TorchScriptExport, VlObservedMatchesVlFieldOnLatticeVertices) {
  torch::Tensor near;
  SdfMap map = ts_vl_map(57, Eigen::Matrix4d::Identity(), &near);
  VlDecoder decoder = ts_vl_decoder(58);
  map.vl_decoder_hash = module_content_hash(*decoder);
  const GridSpec& spec = map.submaps[0].vl->spec();
  // Cells at both box corners allocated, so the last vertex is where the rule bites.
  const Eigen::Vector3d& a = spec.bounds_min;
  const Eigen::Vector3d& b = spec.bounds_max;
  map.submaps[0].vl->allocate_near(torch::tensor({{a.x(), a.y(), a.z()}, {b.x(), b.y(), b.z()}}).to(torch::kFloat32), 0.05);
  auto m = make_torchscript_map(map, decoder);
  std::vector<double> v;
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    for (int64_t i = 0; i < r[0]; ++i) {
      for (int64_t j = 0; j < r[1]; ++j) {
        for (int64_t k = 0; k < r[2]; ++k) {
          const Eigen::Vector3d p = spec.vertex_position(l, i, j, k);
          v.insert(v.end(), {p.x(), p.y(), p.z()});
        }
      }
    }
  }
  for (const auto& p : {spec.bounds_min, spec.bounds_max}) v.insert(v.end(), {p.x(), p.y(), p.z()});
  const auto pts = torch::tensor(v, torch::kFloat64).reshape({-1, 3}).to(torch::kFloat32);
  VlField field(map.submaps[0].vl, decoder);
  torch::NoGradGuard no_grad;
  const auto obs = field->observed(pts);
  EXPECT_TRUE(torch::equal(m.get_method("vl_observed")({pts}).toTensor(), obs));
  EXPECT_GT(obs.sum().item<int64_t>(), 0);
  EXPECT_LT(max_abs_diff(m.get_method("vl")({pts}).toTensor(), field->features_no_grad(pts)), kTol);
}

// Submaps 0 (no VL grid), 1 and 2 (VL grids, overlapping boxes, other poses).
TEST(TorchScriptExport, FusedVlMapTakesTheFirstSubmapAllocatedThere) {
  torch::Tensor near1, near2;
  SdfMap m = test::random_map(false, Eigen::Matrix4d::Identity(), 61);
  SdfMap b = ts_vl_map(62, test::tilted_pose(), &near1);
  Eigen::Matrix4d T2 = Eigen::Matrix4d::Identity();
  T2.topRightCorner<3, 1>() = Eigen::Vector3d(0.3, 0.1, -0.05);
  SdfMap c = ts_vl_map(63, T2, &near2);
  // c's VL grid also covers 5 of b's seeds: there submap 1 must win.
  c.submaps[0].vl->allocate_near(ts_vl_to_world(T2.inverse() * test::tilted_pose(), near1.slice(0, 0, 5)), 0.05);
  SdfField f0 = m.field();
  for (const SdfMap* s : {&b, &c}) {
    SdfField f = s->field();
    m.submaps.push_back({SdfField(f->grid(), f0->decoder(), f->T_world_submap()), HierarchicalGrid(nullptr),
                         s->submaps[0].vl});
  }
  VlDecoder decoder = ts_vl_decoder(64);
  m.vl_decoder_hash = module_content_hash(*decoder);
  const std::string path = test::temp_dir("ts_vl_fused") + "/map.pt";
  export_sdf_map(m, path, decoder);
  auto ts = torch::jit::load(path);
  EXPECT_TRUE(ts.attr("has_vl").toBool());
  // Probes around both VL grids' seeds, plus seeds of one read in the other's frame.
  const auto pts = torch::cat({ts_vl_probes(b, near1, 65), ts_vl_probes(c, near2, 66),
                               ts_vl_to_world(T2, near1), ts_vl_to_world(test::tilted_pose(), near2)});
  VlField v1(m.submaps[1].vl, decoder, m.submaps[1].field->T_world_submap());
  VlField v2(m.submaps[2].vl, decoder, m.submaps[2].field->T_world_submap());
  torch::NoGradGuard no_grad;
  const auto o1 = v1->observed(pts), o2 = v2->observed(pts);
  const auto second = (o2 & ~o1).unsqueeze(1);
  const auto vl_cpp = torch::where(second, v2->features_no_grad(pts), v1->features_no_grad(pts));
  const TsVlOutputs out = ts_vl_outputs(ts, pts);
  EXPECT_TRUE(torch::equal(out.observed, o1 | o2));
  const double dv = max_abs_diff(vl_cpp, out.vl);
  EXPECT_LT(dv, kTol);
  const int64_t n1 = o1.sum().item<int64_t>(), n2 = (o2 & ~o1).sum().item<int64_t>(),
                both = (o1 & o2).sum().item<int64_t>();
  std::printf("  %lld points: %lld from submap 1, %lld from submap 2 (%lld in both); max |vl diff| %.3g\n",
              static_cast<long long>(pts.size(0)), static_cast<long long>(n1), static_cast<long long>(n2),
              static_cast<long long>(both), dv);
  EXPECT_GT(n1, 100);
  EXPECT_GT(n2, 100);
  EXPECT_GT(both, 0);
  // The SDF side is still the fused field's.
  EXPECT_LT(max_abs_diff(marked_sdf(m, m.fused()->forward(pts), pts), ts.forward({pts}).toTensor()), kTol);
  EXPECT_EQ(ts_vl_outputs(ts, torch::zeros({0, 3})).vl.sizes(), (std::vector<int64_t>{0, 768}));
}

}  // namespace
}  // namespace higs
