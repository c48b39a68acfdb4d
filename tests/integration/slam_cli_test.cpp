// higs_infer slam / localize / eval-traj on tiny synthetic rooms and the
// shared evo trajectories: every output is written, the numbers are sane,
// bad input ends with one line and exit code 1.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/base/config.h"
#include "core/geometry/trajectory.h"
#include "core/io/image_io.h"
#include "core/map/map_file.h"
#include "support/test_util.h"

namespace higs {
namespace {

const char* kTinySlam =
    " --set synth.render.width=64 --set synth.render.height=48"
    " --set slam.keyframe_every=3 --set slam.submaps.keyframes_per_submap=2"
    " --set slam.keyframe_translation_m=0 --set slam.keyframe_rotation_deg=0 --set slam.submaps.max_extent_m=30"
    " --set slam.mapping.bootstrap_iterations=10 --set slam.mapping.iterations=3"
    " --set slam.tracking.iterations=5 --set slam.metrics.num_samples=5000"
    " --set slam.mesh_voxel_m=0.05";

std::string decoder_path() { return std::string(HIGS_SOURCE_DIR) + "/weights/sdf_decoder.pt"; }

int count_lines(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += !line.empty() && line[0] != '#';
  return n;
}

TEST(SlamCli, WritesEveryOutputOnATinyRoom) {
  const std::string dir = test::temp_dir("slam_cli");
  const auto r = test::run_command(test::bin("higs_infer") + " --quiet slam --dataset synth:3:10 --odometry dataset --out " +
                                   dir + "/out --decoder " + decoder_path() + kTinySlam);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"map.higs", "mesh.ply", "sdf_slice.png", "trajectory.txt", "trajectory_kitti.txt",
                        "odometry.txt", "trajectory.png", "metrics.json", "config.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/out/" + f)) << f;
  }
  EXPECT_EQ(count_lines(dir + "/out/trajectory.txt"), 10);
  EXPECT_EQ(count_lines(dir + "/out/trajectory_kitti.txt"), 10);
  EXPECT_EQ(read_tum_trajectory(dir + "/out/odometry.txt").size(), 10u);
  const Json m = load_json_file(dir + "/out/metrics.json");
  EXPECT_EQ(m["frames"], 10);
  EXPECT_EQ(m["keyframes"], 4);   // frames 0, 3, 6, 9
  EXPECT_EQ(m["submaps"], 2);     // two keyframes per submap
  EXPECT_GT(m["fps"].get<double>(), 0.0);
  for (const char* k : {"ate", "odometry_ate", "rpe"}) ASSERT_TRUE(m.contains(k)) << k;
  EXPECT_GE(m["ate"]["translation_m"]["rmse"].get<double>(), 0.0);
  EXPECT_LT(m["ate"]["translation_m"]["rmse"].get<double>(), 0.5);
  for (const char* k : {"odometry_s", "tracking_s", "mapping_s", "meshing_s", "load_s"}) {
    EXPECT_GE(m["timings_s"][k].get<double>(), 0.0) << k;
  }
  EXPECT_TRUE(m.contains("fscore"));
  const HigsMap map = load_map(dir + "/out/map.higs");
  EXPECT_EQ(map.submaps.size(), 2u);

  // The saved map localises the same frames; then the map's mesh command works on it.
  const auto l = test::run_command(test::bin("higs_infer") + " --quiet localize --map " + dir + "/out/map.higs --decoder " +
                                   decoder_path() + " --dataset synth:3:6 --out " + dir + "/loc" +
                                   " --set synth.render.width=64 --set synth.render.height=48"
                                   " --set localize.tracking.iterations=5");
  ASSERT_EQ(l.exit_code, 0) << l.output;
  const Json lm = load_json_file(dir + "/loc/metrics.json");
  EXPECT_EQ(lm["frames"], 6);
  EXPECT_TRUE(lm.contains("ate_unaligned"));
  EXPECT_EQ(count_lines(dir + "/loc/trajectory.txt"), 6);
  const auto me = test::run_command(test::bin("higs_infer") + " --quiet mesh --map " + dir + "/out/map.higs --decoder " +
                                    decoder_path() + " --voxel 0.05 --out " + dir + "/m.ply");
  ASSERT_EQ(me.exit_code, 0) << me.output;
  const auto re = test::run_command(test::bin("higs_infer") + " --quiet render --map " + dir + "/out/map.higs --decoder " +
                                    decoder_path() + " --map-voxel 0.05 --width 64 --height 48 --out " + dir + "/r.png");
  ASSERT_EQ(re.exit_code, 0) << re.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/r.png"));
}

TEST(SlamCli, BadInputEndsWithOneLine) {
  const std::string dir = test::temp_dir("slam_cli_bad");
  const std::string infer = test::bin("higs_infer") + " --quiet ";
  // A map without a decoder record.
  HigsMap empty;
  Submap s;
  s.grids.emplace("sdf", HierarchicalGrid(GridSpec::default_sdf({0, 0, 0}, {1, 1, 1})));
  empty.submaps.push_back(std::move(s));
  save_map(dir + "/nodec.higs", empty);
  auto r = test::run_command(infer + "localize --map " + dir + "/nodec.higs --decoder " + decoder_path() +
                             " --dataset synth:1:2 --out " + dir + "/o2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("decoder"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  // A NaN initial pose (refused before the map is read).
  r = test::run_command(infer + "localize --map " + dir + "/nodec.higs --dataset synth:1:2 --out " + dir +
                        "/o --initial-pose \"0 0 nan 0 0 0 1\"");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--initial-pose"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  // --odometry gt on a TUM sequence without groundtruth.txt.
  const std::string tum = dir + "/tum";
  std::filesystem::create_directories(tum + "/depth");
  std::string depth_txt = "# timestamp filename\n";
  for (int i = 0; i < 2; ++i) {
    const std::string f = "depth/" + std::to_string(i) + ".png";
    write_depth_png(tum + "/" + f, torch::full({12, 16}, 1.5f), 5000.0);
    depth_txt += std::to_string(100.0 + i / 30.0) + " " + f + "\n";
  }
  std::ofstream(tum + "/depth.txt") << depth_txt;
  std::ofstream(tum + "/rgb.txt") << "# no colour\n";
  std::ofstream(tum + "/intrinsics.json") << R"({"width": 16, "height": 12, "fx": 12.5, "fy": 12.0, "cx": 7.5, "cy": 5.5})";
  r = test::run_command(infer + "slam --dataset tum:" + tum + " --odometry gt --decoder " + decoder_path() + " --out " +
                        dir + "/o4");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no ground-truth poses"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  // --odometry dataset on a dataset without odometry (a folder without odometry.txt).
  const auto w = test::run_command(infer + "synth --seed 1 --frames 2 --out " + dir +
                                   "/ds --set synth.render.width=32 --set synth.render.height=24");
  ASSERT_EQ(w.exit_code, 0) << w.output;
  std::filesystem::remove(dir + "/ds/odometry.txt");
  r = test::run_command(infer + "slam --dataset synthdir:" + dir + "/ds --odometry dataset --decoder " +
                        decoder_path() + " --out " + dir + "/o3");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("odometry"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(EvalTrajCli, ReproducesEvoReferenceValues) {
  HIGS_REQUIRE_DATA(dir, "evo-trajectories/data");
  const std::string out = test::temp_dir("eval_traj") + "/r.json";
  const auto r = test::run_command(test::bin("higs_infer") + " --quiet eval-traj --format kitti --align se3 --ref " +
                                   dir + "/KITTI_00_gt.txt --est " + dir + "/KITTI_00_ORB.txt --rpe-delta 10 --rpe-unit m --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json j = load_json_file(out);
  // evo_ape kitti KITTI_00_gt.txt KITTI_00_ORB.txt -a: rmse 1.3034 m; evo_rpe --delta 10 --delta_unit m: 0.2263 m.
  EXPECT_NEAR(j["ate"]["translation_m"]["rmse"].get<double>(), 1.3034, 5e-4);
  EXPECT_NEAR(j["ate"]["translation_m"]["mean"].get<double>(), 1.1570, 5e-4);
  EXPECT_NEAR(j["rpe"]["translation_m"]["rmse"].get<double>(), 0.2263, 5e-4);
  EXPECT_NE(r.output.find("ATE translation"), std::string::npos);
}

}  // namespace
}  // namespace higs
