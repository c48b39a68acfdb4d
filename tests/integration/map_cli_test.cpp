// higs_infer map / demo on a tiny synthetic room: every output is written
// and the numbers are sane.
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <filesystem>

#include "cli/common/weights.h"
#include "core/base/config.h"
#include "core/io/ply_io.h"
#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_map_io.h"
#include "support/test_util.h"

namespace higs {
namespace {

std::string tiny_decoder(const std::string& dir) {
  torch::manual_seed(0);
  SdfDecoder d;
  const std::string p = dir + "/decoder.pt";
  save_sdf_decoder(p, d);
  return p;
}

const char* kTiny =
    " --set synth.render.width=48 --set synth.render.height=32"
    " --set map.mapping.frames_per_batch=3 --set map.mapping.min_rays_per_epoch=0"
    " --set map.metrics.num_samples=20000"
    " --set map.mesh_voxel_m=0.05";

TEST(MapCli, WritesMapMeshAndMetrics) {
  const std::string dir = test::temp_dir("map_cli");
  const std::string dec = tiny_decoder(dir);
  const auto r = test::run_command(test::bin("higs_infer") + " --quiet map --dataset synth:4:6 --out " +
                                   dir + "/out --decoder " + dec + " --epochs 3" + kTiny);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"map.higs", "mesh.ply", "metrics.json", "config.json", "sdf_slice.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/out/" + f)) << f;
  }
  const Json m = load_json_file(dir + "/out/metrics.json");
  EXPECT_GT(m["time_s"].get<double>(), 0.0);
  for (const char* k : {"load", "mapping", "meshing", "evaluation", "writing"}) {
    EXPECT_GE(m["time_breakdown_s"][k].get<double>(), 0.0) << k;
  }
  EXPECT_GT(m["map_bytes"].get<int64_t>(), 0);
  EXPECT_EQ(m["frames"], 6);
  EXPECT_EQ(m["mapping"]["epochs"], 3);
  EXPECT_EQ(m["mapping"]["history"]["loss"].size(), 3u);
  EXPECT_DOUBLE_EQ(m["fscore_threshold_m"].get<double>(), 0.05);
  ASSERT_TRUE(m.contains("fscore"));
  EXPECT_GE(m["fscore"].get<double>(), 0.0);
  EXPECT_LE(m["fscore"].get<double>(), 1.0);
  EXPECT_TRUE(m.contains("chamfer_l1_m"));
  EXPECT_TRUE(m.contains("accuracy_m"));
  EXPECT_TRUE(m.contains("completeness_m"));
  EXPECT_EQ(m["config"]["map"]["mapping"]["epochs"], 3);

  // The map reloads with the decoder it was made with and has an observed grid.
  const SdfMap map = load_sdf_map(dir + "/out/map.higs", load_sdf_decoder(dec));
  EXPECT_TRUE(map.observed());
  const TriangleMesh mesh = read_ply(dir + "/out/mesh.ply");
  EXPECT_EQ(mesh.num_faces(), m["mesh_faces"].get<int64_t>());

  // `mesh` on the saved map at the same spacing gives the very mesh `map` wrote:
  // both go through the one mesher (models/fields/sdf_map_mesh.h).
  const auto rm = test::run_command(test::bin("higs_infer") + " --quiet mesh --map " + dir +
                                    "/out/map.higs --decoder " + dec + " --voxel 0.05 --out " + dir +
                                    "/remesh.ply");
  ASSERT_EQ(rm.exit_code, 0) << rm.output;
  const TriangleMesh remesh = read_ply(dir + "/remesh.ply");
  ASSERT_GT(mesh.num_faces(), 0);
  EXPECT_TRUE(torch::equal(remesh.faces, mesh.faces));
  EXPECT_TRUE(torch::allclose(remesh.vertices, mesh.vertices, 0.0, 1e-6));

  // The slice covers the map's box at 2 cm per pixel (plus the legend below).
  const cv::Mat slice = cv::imread(dir + "/out/sdf_slice.png");
  ASSERT_FALSE(slice.empty());
  const auto& spec = map.field()->grid()->spec();
  EXPECT_NEAR(slice.cols, (spec.bounds_max.x() - spec.bounds_min.x()) / 0.02, 1.0);
  EXPECT_GE(slice.rows, (spec.bounds_max.y() - spec.bounds_min.y()) / 0.02 - 1.0);
}

TEST(MapCli, ErrorsAreOneLine) {
  const std::string dir = test::temp_dir("map_cli_err");
  auto r = test::run_command(test::bin("higs_infer") + " map --dataset synth:x --out " + dir +
                             " --decoder " + tiny_decoder(dir));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("synth:SEED"), std::string::npos) << r.output;
  r = test::run_command(test::bin("higs_infer") + " map --dataset synth:1 --out " + dir +
                        " --decoder " + dir + "/missing.pt");
  EXPECT_EQ(r.exit_code, 1);
}

TEST(MapCli, DemoPrintsASummary) {
  const std::string dir = test::temp_dir("demo_cli");
  const std::string dec = tiny_decoder(dir);
  const auto r = test::run_command(test::bin("higs_infer") + " --quiet demo --out " + dir +
                                   "/demo --decoder " + dec + " --epochs 1" + kTiny +
                                   " --set map.max_frames=4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("F-score@5cm"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/demo/metrics.json"));
}

TEST(WeightsPath, FindsFilesThroughTheEnvironment) {
  const std::string dir = test::temp_dir("weights_path");
  tiny_decoder(dir);
  ::setenv("HIGS_WEIGHTS_DIR", dir.c_str(), 1);
  EXPECT_EQ(std::filesystem::path(cli::default_weights_path("decoder.pt")).filename(), "decoder.pt");
  try {
    cli::default_weights_path("no_such_weights.pt");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("HIGS_WEIGHTS_DIR"), std::string::npos);
  }
  ::unsetenv("HIGS_WEIGHTS_DIR");
}

TEST(WeightsPath, RecordedPathsAreRelativeInsideTheWorkingDirectory) {
  const std::string cwd = std::filesystem::current_path().string();
  EXPECT_EQ(cli::recorded_path(cwd + "/weights/../weights/x.pt"), "weights/x.pt");
  EXPECT_EQ(cli::recorded_path("weights/x.pt"), "weights/x.pt");
  const std::string outside = std::filesystem::path(cwd).parent_path().string() + "/elsewhere/x.pt";
  EXPECT_EQ(cli::recorded_path(outside), outside);
}

TEST(WeightsPath, ShippedWeightsAreRecordedAsTheSourceTreeNamesThem) {
  const std::string dir = std::filesystem::temp_directory_path() / "higs_recorded_weights";
  ::setenv("HIGS_WEIGHTS_DIR", dir.c_str(), 1);
  EXPECT_EQ(cli::recorded_path(dir + "/sub/../sdf_decoder.pt"), "weights/sdf_decoder.pt");
  ::unsetenv("HIGS_WEIGHTS_DIR");
}

}  // namespace
}  // namespace higs
