// higs_infer align and slam --align on a tiny synthetic room: the aligned
// map, the report and the table are written, the input map is untouched,
// submap 0 keeps its pose, a one-submap map passes through unchanged, and
// bad input ends with one line and exit code 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/base/config.h"
#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_map_io.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

const char* kTinyAlignSlam =
    " --set synth.render.width=64 --set synth.render.height=48"
    " --set slam.keyframe_every=3 --set slam.submaps.keyframes_per_submap=2"
    " --set slam.keyframe_translation_m=0 --set slam.keyframe_rotation_deg=0 --set slam.submaps.max_extent_m=30"
    " --set slam.mapping.bootstrap_iterations=10 --set slam.mapping.iterations=3"
    " --set slam.tracking.iterations=5 --set slam.metrics.num_samples=5000"
    " --set slam.mesh_voxel_m=0.05 --set align.level_iterations=[5,5] --set align.final_iterations=3";

std::string shipped_decoder() { return std::string(HIGS_SOURCE_DIR) + "/weights/sdf_decoder.pt"; }

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AlignCli, SlamAlignsAndAlignRewritesPosesOnly) {
  const std::string dir = test::temp_dir("align_cli");
  auto r = test::run_command(test::bin("higs_infer") + " --quiet slam --align --dataset synth:3:10 --odometry dataset --out " +
                             dir + "/slam --decoder " + shipped_decoder() + kTinyAlignSlam);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json m = load_json_file(dir + "/slam/metrics.json");
  ASSERT_TRUE(m.contains("alignment")) << m.dump();
  EXPECT_EQ(m["alignment"]["stages"].size(), 3u);
  EXPECT_GE(m["timings_s"]["alignment_s"].get<double>(), 0.0);
  EXPECT_EQ(load_json_file(dir + "/slam/config.json")["align"]["level_iterations"], Json({5, 5}));

  const std::string in = dir + "/slam/map.higs";
  const std::string before = file_bytes(in);
  r = test::run_command(test::bin("higs_infer") + " align --map " + in + " --out " + dir + "/aligned.higs --decoder " +
                        shipped_decoder() + " --iterations 4,4,2 --radius 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("correction_deg"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("latent l=2"), std::string::npos) << r.output;
  EXPECT_EQ(file_bytes(in), before);  // the input is untouched
  const Json rep = load_json_file(dir + "/align.json");
  ASSERT_EQ(rep["stages"].size(), 3u);
  EXPECT_EQ(rep["stages"][0]["cost"].size(), 5u);  // before each of 4 steps, then after
  EXPECT_EQ(rep["stages"][2]["name"], "sdf");
  EXPECT_EQ(rep["config"]["trust_region"]["radius_m"], 0.1);
  EXPECT_TRUE(std::filesystem::exists(dir + "/aligned.higs.config.json"));

  const SdfDecoder dec = load_sdf_decoder(shipped_decoder());
  const SdfMap a = load_sdf_map(in, dec), b = load_sdf_map(dir + "/aligned.higs", dec);
  ASSERT_EQ(a.num_submaps(), b.num_submaps());
  EXPECT_EQ((a.submaps[0].field->T_world_submap() - b.submaps[0].field->T_world_submap()).norm(), 0.0);
  for (int s = 0; s < a.num_submaps(); ++s) {
    EXPECT_TRUE(torch::equal(a.submaps[size_t(s)].field->grid()->level_features(1),
                             b.submaps[size_t(s)].field->grid()->level_features(1)));
  }
  r = test::run_command(test::bin("higs_infer") + " --quiet mesh --map " + dir + "/aligned.higs --out " + dir +
                        "/aligned.ply --decoder " + shipped_decoder() + " --voxel 0.05");
  EXPECT_EQ(r.exit_code, 0) << r.output;

  // Bad input: the input as output, a wrong iteration count, a level the grids lack.
  for (const std::string& bad : {" --out " + in, " --out " + dir + "/x.higs --iterations 1,2",
                                 " --out " + dir + "/x.higs --levels 1,3"}) {
    r = test::run_command(test::bin("higs_infer") + " --quiet align --map " + in + " --decoder " + shipped_decoder() + bad);
    EXPECT_EQ(r.exit_code, 1) << bad << "\n" << r.output;
    EXPECT_FALSE(r.output.empty()) << bad;
  }
}

TEST(AlignCli, OneSubmapMapPassesThroughWithAMessage) {
  const std::string dir = test::temp_dir("align_cli_one");
  SdfMap map = test::sphere_map();
  save_sdf_decoder(dir + "/dec.pt", map.submaps[0].field->decoder());
  save_sdf_map(dir + "/one.higs", map);
  const auto r = test::run_command(test::bin("higs_infer") + " align --map " + dir + "/one.higs --out " + dir +
                                   "/out.higs --decoder " + dir + "/dec.pt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("nothing to align"), std::string::npos) << r.output;
  const SdfMap back = load_sdf_map(dir + "/out.higs", load_sdf_decoder(dir + "/dec.pt"));
  EXPECT_EQ(back.num_submaps(), 1);
  EXPECT_EQ(load_json_file(dir + "/align.json")["stages"].size(), 0u);
}

}  // namespace
}  // namespace higs
