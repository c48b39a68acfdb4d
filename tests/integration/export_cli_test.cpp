// higs_infer export end to end: a small map and decoder written here, the
// exported modules loaded by Debian's Python torch and compared with the C++
// model's values (a map with a VL grid exported by the library directly).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include <fstream>
#include <sstream>

#include "core/base/file_util.h"
#include "core/map/map_file.h"
#include "models/export/torchscript_export.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

constexpr const char* kPython = "/usr/bin/python3";

// Reads a whitespace table of floats (one row per line).
std::vector<std::vector<double>> read_rows(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> r;
    std::string token;  // strtod reads "nan" (operator>> does not)
    while (s >> token) r.push_back(std::strtod(token.c_str(), nullptr));
    if (!r.empty()) rows.push_back(r);
  }
  return rows;
}

void write_rows(const std::string& path, const torch::Tensor& t) {
  const auto a = t.to(torch::kFloat64).contiguous();
  std::ostringstream s;
  s.precision(9);
  for (int64_t i = 0; i < a.size(0); ++i) {
    for (int64_t j = 0; j < a.size(1); ++j) s << (j ? " " : "") << a[i][j].item<double>();
    s << "\n";
  }
  write_file_atomic(path, s.str());
}

// Skips the test when the system Python or its torch is missing.
#define HIGS_REQUIRE_PYTHON_TORCH()                                                      \
  if (test::run_command(std::string(kPython) + " -c 'import torch'").exit_code != 0)     \
  GTEST_SKIP() << kPython << " with torch (Debian python3-torch) not available"

// Python side: load the module, evaluate forward / features / gradient at
// the points file, write one row per point: sdf, features..., gx gy gz.
constexpr const char* kMapScript = R"PY(
import sys, torch
m = torch.jit.load(sys.argv[1])
pts = torch.tensor([[float(v) for v in l.split()] for l in open(sys.argv[2]) if l.strip()],
                   dtype=torch.float32)
with torch.no_grad():
    h = m(pts)
    f = m.features(pts)
g = m.sdf_and_gradient(pts)[1]
rows = torch.cat([h.unsqueeze(1), f, g], 1).double().tolist()
with open(sys.argv[3], "w") as o:
    for r in rows:
        o.write(" ".join("%.9g" % v for v in r) + "\n")
print("python: map module ok", tuple(f.shape))
)PY";

constexpr const char* kDecoderScript = R"PY(
import sys, torch
m = torch.jit.load(sys.argv[1])
f = torch.tensor([[float(v) for v in l.split()] for l in open(sys.argv[2]) if l.strip()],
                 dtype=torch.float32)
with torch.no_grad():
    h = m(f)
with open(sys.argv[3], "w") as o:
    for v in h.double().tolist():
        o.write("%.9g\n" % v)
print("python: decoder module ok", tuple(h.shape))
)PY";

struct Written {
  std::string dir, map, decoder;
};

Written write_map(const std::string& name, bool sparse) {
  Written w;
  w.dir = test::temp_dir(name);
  w.map = w.dir + "/map.higs";
  w.decoder = w.dir + "/sdf_decoder.pt";
  SdfMap map = test::random_map(sparse, test::tilted_pose(), 21);
  save_sdf_map(w.map, map);
  save_sdf_decoder(w.decoder, map.field()->decoder());
  return w;
}

void check_python_map(const Written& w, bool sparse) {
  const std::string pt = w.dir + "/map.pt";
  auto r = test::run_command(test::bin("higs_infer") + " export --map " + w.map + " --decoder " +
                             w.decoder + " --out " + pt);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(pt + ".config.json"));

  // Expected values from the C++ model as saved on disk.
  SdfMap map = load_sdf_map(w.map, load_sdf_decoder(w.decoder));
  const auto pts = test::probe_points(map, 300, 22);
  auto [h, g] = map.field()->sdf_and_gradient(pts);
  torch::Tensor f;
  {
    torch::NoGradGuard no_grad;
    const Eigen::Matrix4d T = map.field()->T_world_submap().inverse();
    auto R = torch::empty({3, 3}), t = torch::empty({3});
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
      t[i] = T(i, 3);
    }
    f = map.field()->grid()->query(torch::addmm(t, pts, R.t()));
  }
  // The text round trip of the points is exact at 9 digits; compare the
  // C++ values at the points Python reads back.
  write_rows(w.dir + "/points.txt", pts);
  write_file_atomic(w.dir + "/check.py", kMapScript);
  r = test::run_command(std::string(kPython) + " " + w.dir + "/check.py " + pt + " " + w.dir +
                        "/points.txt " + w.dir + "/python.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = read_rows(w.dir + "/python.txt");
  ASSERT_EQ(int64_t(rows.size()), pts.size(0));
  const int64_t D = f.size(1);
  double max_h = 0, max_f = 0, max_g = 0, g_scale = 1;
  int64_t sparse_zero = 0, outside = 0;
  const torch::Tensor inside = map.fused()->inside_any(pts);
  for (int64_t i = 0; i < pts.size(0); ++i) {
    ASSERT_EQ(int64_t(rows[i].size()), 1 + D + 3);
    // Outside the grid box the exported map answers NaN with a zero gradient.
    if (!inside[i].item<bool>()) {
      EXPECT_TRUE(std::isnan(rows[i][0])) << i;
      for (int a = 0; a < 3; ++a) EXPECT_EQ(rows[i][1 + D + a], 0.0) << i;
      ++outside;
      continue;
    }
    max_h = std::max(max_h, std::abs(rows[i][0] - h[i].item<double>()));
    bool fine_zero = true;
    for (int64_t d = 0; d < D; ++d) {
      max_f = std::max(max_f, std::abs(rows[i][1 + d] - f[i][d].item<double>()));
      if (d >= 4 && rows[i][1 + d] != 0.0) fine_zero = false;
    }
    sparse_zero += fine_zero;
    for (int a = 0; a < 3; ++a) {
      g_scale = std::max(g_scale, std::abs(g[i][a].item<double>()));
      max_g = std::max(max_g, std::abs(rows[i][1 + D + a] - g[i][a].item<double>()));
    }
  }
  EXPECT_GT(outside, 0);
  EXPECT_LT(max_h, 1e-5);
  EXPECT_LT(max_f, 1e-5);
  EXPECT_LT(max_g, 1e-5 * g_scale);
  if (sparse) {
    EXPECT_GT(sparse_zero, 10);  // cells without sparse features read zero
  }
}

TEST(ExportCli, PythonLoadsDenseMapAndMatches) {
  HIGS_REQUIRE_PYTHON_TORCH();
  check_python_map(write_map("export_dense", false), false);
}

TEST(ExportCli, PythonLoadsSparseMapAndMatches) {
  HIGS_REQUIRE_PYTHON_TORCH();
  check_python_map(write_map("export_sparse", true), true);
}

TEST(ExportCli, PythonLoadsBareDecoder) {
  HIGS_REQUIRE_PYTHON_TORCH();
  const Written w = write_map("export_decoder", false);
  const std::string pt = w.dir + "/decoder_ts.pt";
  auto r = test::run_command(test::bin("higs_infer") + " export --decoder " + w.decoder +
                             " --out " + pt);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  torch::manual_seed(5);
  const auto feats = torch::randn({200, 8});
  write_rows(w.dir + "/features.txt", feats);
  // Compare at the features as Python parses them (9 digits).
  std::vector<float> parsed;
  for (const auto& row : read_rows(w.dir + "/features.txt"))
    for (double v : row) parsed.push_back(float(v));
  const auto f = torch::tensor(parsed).reshape({-1, 8});
  SdfDecoder decoder = load_sdf_decoder(w.decoder);
  torch::NoGradGuard no_grad;
  const auto h = decoder->forward(f);
  write_file_atomic(w.dir + "/check.py", kDecoderScript);
  r = test::run_command(std::string(kPython) + " " + w.dir + "/check.py " + pt + " " + w.dir +
                        "/features.txt " + w.dir + "/python.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = read_rows(w.dir + "/python.txt");
  ASSERT_EQ(int64_t(rows.size()), 200);
  double max_d = 0;
  for (int64_t i = 0; i < 200; ++i) max_d = std::max(max_d, std::abs(rows[i][0] - h[i].item<double>()));
  EXPECT_LT(max_d, 1e-5);
}

TEST(ExportCli, DefaultDecoderComesFromWeightsDir) {
  const Written w = write_map("export_weights_dir", false);
  auto r = test::run_command("HIGS_WEIGHTS_DIR=" + w.dir + " " + test::bin("higs_infer") +
                             " export --map " + w.map + " --out " + w.dir + "/map.pt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command("HIGS_WEIGHTS_DIR=" + w.dir + "/nowhere " + test::bin("higs_infer") +
                        " export --map " + w.map + " --out " + w.dir + "/map2.pt");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("sdf_decoder.pt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("HIGS_WEIGHTS_DIR"), std::string::npos) << r.output;
}

TEST(ExportCli, RejectsAnotherDecoderAndMissingInputs) {
  const Written w = write_map("export_errors", false);
  torch::manual_seed(99);
  SdfDecoder other(SdfDecoderConfig{});
  save_sdf_decoder(w.dir + "/other.pt", other);
  auto r = test::run_command(test::bin("higs_infer") + " export --map " + w.map + " --decoder " +
                             w.dir + "/other.pt --out " + w.dir + "/map.pt");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("decoder"), std::string::npos) << r.output;
  r = test::run_command(test::bin("higs_infer") + " export --map " + w.map + " --decoder " +
                        w.dir + "/other.pt --allow-other-decoder --out " + w.dir + "/map.pt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(test::bin("higs_infer") + " export --out " + w.dir + "/x.pt");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--map"), std::string::npos) << r.output;
}

// Python side of a map with a VL grid: has_vl, then one row per point:
// vl_observed (0/1) and the 768 values of vl; empty input keeps its width.
constexpr const char* kVlMapScript = R"PY(
import sys, torch
m = torch.jit.load(sys.argv[1])
assert m.has_vl, "has_vl is False"
pts = torch.tensor([[float(v) for v in l.split()] for l in open(sys.argv[2]) if l.strip()],
                   dtype=torch.float32)
with torch.no_grad():
    v = m.vl(pts)
    o = m.vl_observed(pts)
    f = m.vl_features(pts)
    e = m.vl(torch.zeros(0, 3))
assert tuple(f.shape) == (pts.shape[0], 128), f.shape
assert tuple(e.shape) == (0, 768), e.shape
rows = torch.cat([o.double().unsqueeze(1), v.double()], 1).tolist()
with open(sys.argv[3], "w") as out:
    for r in rows:
        out.write(" ".join("%.9g" % x for x in r) + "\n")
print("python: vl map ok", tuple(v.shape), int(o.sum()))
)PY";

// A random map with a VL grid as the mapper makes it (2 sparse levels x 64,
// allocated around 8 seeds, submap frame), mapped with `decoder`.
struct VlExportMap {
  SdfMap map;
  torch::Tensor seeds;
};

VlExportMap export_vl_map(VlDecoder& decoder) {
  SdfMap map = test::random_map(true, test::tilted_pose(), 71);
  const GridSpec& sdf = map.field()->grid()->spec();
  GridSpec spec = sdf;
  spec.levels = {{0.5, 64, true}, {0.1, 64, true}};
  HierarchicalGrid grid(spec, GridInitConfig{"normal", 0.1, "normal", 0.1});
  const auto lo = torch::tensor({sdf.bounds_min.x(), sdf.bounds_min.y(), sdf.bounds_min.z()});
  const auto hi = torch::tensor({sdf.bounds_max.x(), sdf.bounds_max.y(), sdf.bounds_max.z()});
  const auto seeds = (lo + torch::rand({8, 3}, torch::kFloat64) * (hi - lo)).to(torch::kFloat32);
  grid->allocate_near(seeds, 0.05);
  map.submaps[0].vl = grid;
  map.vl_decoder_hash = module_content_hash(*decoder);
  return {map, seeds};
}

// Python loads the export `pt` of `m.map` and its vl / vl_observed match
// VlField at probes around the box and about the seeds.
void check_python_vl_map(const std::string& dir, const std::string& pt, const VlExportMap& m,
                         VlDecoder decoder) {
  SdfMap map = m.map;
  const Eigen::Matrix4d& T = map.field()->T_world_submap();
  auto R = torch::empty({3, 3}), t = torch::empty({3});
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  torch::manual_seed(73);
  const auto around = m.seeds.repeat({25, 1}) + 0.05 * torch::randn({200, 3});
  const auto pts = torch::cat({test::probe_points(map, 200, 72), torch::addmm(t, around, R.t())});
  write_rows(dir + "/points.txt", pts);
  write_file_atomic(dir + "/check.py", kVlMapScript);
  const auto r = test::run_command(std::string(kPython) + " " + dir + "/check.py " + pt + " " + dir +
                                   "/points.txt " + dir + "/python.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  VlField field(map.submaps[0].vl, decoder, T);
  const auto vl = field->features_no_grad(pts);
  const auto observed = field->observed(pts);
  const auto rows = read_rows(dir + "/python.txt");
  ASSERT_EQ(int64_t(rows.size()), pts.size(0));
  double max_d = 0;
  int64_t mismatched = 0, n_observed = 0;
  for (int64_t i = 0; i < pts.size(0); ++i) {
    ASSERT_EQ(rows[i].size(), 769u);
    const bool o = observed[i].item<bool>();
    mismatched += (rows[i][0] != 0.0) != o;
    n_observed += o;
    const auto v = vl[i].to(torch::kFloat64).contiguous();
    const double* d = v.data_ptr<double>();
    for (int64_t k = 0; k < 768; ++k) max_d = std::max(max_d, std::abs(rows[i][1 + k] - d[k]));
  }
  EXPECT_LT(max_d, 1e-5);
  EXPECT_EQ(mismatched, 0);
  EXPECT_GT(n_observed, 20);
  EXPECT_LT(n_observed, pts.size(0) - 20);
}

// The library's export (no CLI) read by Python.
TEST(ExportCli, PythonLoadsVlMapAndMatchesVlField) {
  HIGS_REQUIRE_PYTHON_TORCH();
  const std::string dir = test::temp_dir("export_vl");
  VlDecoder decoder;
  const VlExportMap m = export_vl_map(decoder);
  export_sdf_map(m.map, dir + "/map.pt", decoder);
  check_python_vl_map(dir, dir + "/map.pt", m, decoder);
}

// The CLI: --vl-decoder with --map exports the VL field too.
TEST(ExportCli, VlDecoderFlagExportsTheVlField) {
  HIGS_REQUIRE_PYTHON_TORCH();
  const std::string dir = test::temp_dir("export_vl_cli");
  VlDecoder vl;
  const VlExportMap m = export_vl_map(vl);
  save_sdf_map(dir + "/map.higs", m.map);
  SdfField f = m.map.field();
  save_sdf_decoder(dir + "/sdf.pt", f->decoder());
  save_vl_decoder(dir + "/vl.pt", vl);
  auto r = test::run_command(test::bin("higs_infer") + " --quiet export --map " + dir + "/map.higs --decoder " + dir +
                             "/sdf.pt --vl-decoder " + dir + "/vl.pt --out " + dir + "/map.pt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  check_python_vl_map(dir, dir + "/map.pt", m, vl);
}

}  // namespace
}  // namespace higs
