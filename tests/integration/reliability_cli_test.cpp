// Bad input through the executables: every failure is one line on stderr
// and exit code 1, nothing is lost or half-written, work too big for the
// memory budget is refused before it starts, and a kill -9 at any moment
// leaves the old outputs or the new ones.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "cli/common/sidecar.h"
#include "core/base/config.h"
#include "core/base/file_util.h"
#include "core/io/ply_io.h"
#include "models/decoders/sdf_decoder.h"
#include "support/test_util.h"

namespace higs {
namespace {

namespace fs = std::filesystem;

const char* kTinyRoom =
    " --set synth.render.width=48 --set synth.render.height=32"
    " --set map.mapping.frames_per_batch=3 --set map.mapping.min_rays_per_epoch=0"
    " --set map.metrics.num_samples=20000 --set map.mesh_voxel_m=0.05";

std::string quiet_infer() { return test::bin("higs_infer") + " --quiet"; }

// The error contract: exit 1 and exactly one line mentioning every needle.
void expect_one_line_error(const test::CommandResult& r, const std::vector<std::string>& needles) {
  EXPECT_EQ(r.exit_code, 1) << r.output;
  std::string out = r.output;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_EQ(out.find('\n'), std::string::npos) << "more than one line:\n" << r.output;
  EXPECT_NE(out.find(": error: "), std::string::npos) << r.output;
  for (const auto& n : needles) EXPECT_NE(out.find(n), std::string::npos) << "lacks '" << n << "': " << r.output;
}

// One small map written by `map` (shared by the tests of this file).
struct SmallMap {
  std::string dir, decoder, out, map;
};

const SmallMap& small_map() {
  static const SmallMap m = [] {
    SmallMap s;
    s.dir = test::temp_dir("reliability");
    torch::manual_seed(0);
    SdfDecoder d;
    s.decoder = s.dir + "/decoder.pt";
    save_sdf_decoder(s.decoder, d);
    s.out = s.dir + "/run";
    const auto r = test::run_command(quiet_infer() + " map --dataset synth:4:6 --epochs 2 --decoder " + s.decoder +
                                     " --out " + s.out + kTinyRoom);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    s.map = s.out + "/map.higs";
    return s;
  }();
  return m;
}

TEST(ReliabilityCli, ArgumentErrorsFollowTheContract) {
  expect_one_line_error(test::run_command(test::bin("higs_infer") + " --no-such-flag"), {"--no-such-flag"});
  expect_one_line_error(test::run_command(test::bin("higs_infer") + " mesh --out x.ply"), {"--map"});
  expect_one_line_error(test::run_command(test::bin("higs_train") + " --threads -3"), {"--threads"});
}

TEST(ReliabilityCli, EvalWithANonFiniteVertexIsAnErrorNotACrash) {
  const std::string dir = test::temp_dir("rel_eval_nan");
  TriangleMesh good;
  good.vertices = torch::tensor({{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}});
  good.faces = torch::tensor({{0, 1, 2}}, torch::kInt64);
  write_ply(dir + "/good.ply", good);
  for (const float bad : {std::nanf(""), std::numeric_limits<float>::infinity()}) {
    TriangleMesh m = good;
    m.vertices = good.vertices.clone();
    m.vertices[1][2] = bad;
    write_ply(dir + "/bad.ply", m);
    expect_one_line_error(
        test::run_command(quiet_infer() + " eval --mesh " + dir + "/bad.ply --gt " + dir + "/good.ply --out " + dir + "/e.json"),
        {"--mesh", "bad.ply", "vertex 1 is not finite"});
    expect_one_line_error(
        test::run_command(quiet_infer() + " eval --mesh " + dir + "/good.ply --gt " + dir + "/bad.ply --out " + dir + "/e.json"),
        {"--gt", "bad.ply", "not finite"});
  }
}

TEST(ReliabilityCli, WorkOverTheMemoryBudgetIsRefusedNamingTheKey) {
  const std::string dir = test::temp_dir("rel_budget");
  const std::string base = quiet_infer() + " map --out " + dir + "/o";
  // 2e9 frames: refused at once instead of generating poses for minutes.
  expect_one_line_error(test::run_command(base + " --dataset synth:1:2000000000"),
                        {"synth.frames", "2000000000", "memory budget"});
  expect_one_line_error(test::run_command(base + " --dataset synth:1:4 --set map.mapping.sampling.rays_per_frame=100000000"),
                        {"map.mapping.sampling.rays_per_frame = 100000000", "memory budget"});
  expect_one_line_error(test::run_command(base + " --dataset synth:1:4 --set map.mapping.sampling.rays_per_frame=1000000000"),
                        {"rays_per_frame = 1000000000", "memory budget"});
  // A 1 cm dense level over the room under a 2 GB budget.
  expect_one_line_error(
      test::run_command(base + " --memory-budget 2 --dataset synth:1:2" + kTinyRoom +
                        " --set 'map.mapping.grid.levels=[{\"voxel_size_m\":0.5,\"feature_dim\":4,\"sparse\":false},"
                        "{\"voxel_size_m\":0.01,\"feature_dim\":4,\"sparse\":false}]'"),
      {"grid.levels[1].voxel_size_m", "memory budget of 2.00 GiB"});
  EXPECT_FALSE(fs::exists(dir + "/o"));  // nothing written by a refused run
}

TEST(ReliabilityCli, CorruptOrWrongFilesAreRefusedNamingTheFile) {
  const SmallMap& s = small_map();
  const std::string dir = test::temp_dir("rel_corrupt");
  // One flipped byte near the middle (tensor data) of the map.
  std::string bytes = read_file(s.map);
  bytes[bytes.size() / 2] ^= 0x01;
  write_file_atomic(dir + "/flipped.higs", bytes);
  expect_one_line_error(test::run_command(quiet_infer() + " mesh --map " + dir + "/flipped.higs --decoder " + s.decoder +
                                          " --out " + dir + "/m.ply"),
                        {"flipped.higs", "corrupt"});
  EXPECT_FALSE(fs::exists(dir + "/m.ply"));
  // A TorchScript export given as --decoder.
  ASSERT_EQ(test::run_command(quiet_infer() + " export --map " + s.map + " --decoder " + s.decoder + " --out " + dir +
                              "/map.pt").exit_code, 0);
  expect_one_line_error(test::run_command(quiet_infer() + " mesh --map " + s.map + " --decoder " + dir + "/map.pt --out " +
                                          dir + "/m.ply"),
                        {"map.pt", "is not a HIGS"});
  write_file_atomic(dir + "/junk.pt", "PK but not really an archive");
  expect_one_line_error(test::run_command(quiet_infer() + " mesh --map " + s.map + " --decoder " + dir + "/junk.pt --out " +
                                          dir + "/m.ply"),
                        {"junk.pt"});
}

TEST(ReliabilityCli, PointsTextWithABadFirstRowIsAnError) {
  const SmallMap& s = small_map();
  const std::string dir = test::temp_dir("rel_points");
  write_file_atomic(dir + "/p.txt", "5 8 1abc\n");
  expect_one_line_error(test::run_command(quiet_infer() + " query --map " + s.map + " --decoder " + s.decoder +
                                          " --points " + dir + "/p.txt --out " + dir + "/q.csv"),
                        {"p.txt", "line 1"});
  write_file_atomic(dir + "/h.txt", "x y z\n");
  expect_one_line_error(test::run_command(quiet_infer() + " query --map " + s.map + " --decoder " + s.decoder +
                                          " --points " + dir + "/h.txt --out " + dir + "/q.csv"),
                        {"h.txt", "no points"});
}

TEST(ReliabilityCli, QueryMarksPointsOutsideTheMap) {
  const SmallMap& s = small_map();
  const std::string dir = test::temp_dir("rel_query_nan");
  write_file_atomic(dir + "/p.txt", "1e6 1e6 1e6\nnan 0 0\ninf 0 0\n");
  const auto r = test::run_command(quiet_infer() + " query --map " + s.map + " --decoder " + s.decoder + " --points " +
                                   dir + "/p.txt --out " + dir + "/q.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir + "/q.txt");
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream f(line);
    std::vector<std::string> t;
    for (std::string v; f >> v;) t.push_back(v);
    ASSERT_EQ(t.size(), 8u) << line;
    EXPECT_TRUE(std::isnan(std::strtod(t[3].c_str(), nullptr))) << line;  // sdf
    for (int a = 4; a < 7; ++a) EXPECT_EQ(std::strtod(t[a].c_str(), nullptr), 0.0) << line;
    EXPECT_EQ(std::strtod(t[7].c_str(), nullptr), 0.0) << line;  // not observed
    ++rows;
  }
  EXPECT_EQ(rows, 3);
}

TEST(ReliabilityCli, OutputsNeverReplaceInputs) {
  const SmallMap& s = small_map();
  const std::string before = read_file(s.map);
  expect_one_line_error(test::run_command(quiet_infer() + " mesh --map " + s.map + " --decoder " + s.decoder + " --out " + s.map),
                        {"--out", "is the input --map"});
  EXPECT_EQ(read_file(s.map), before);
  const std::string dir = test::temp_dir("rel_same");
  write_file_atomic(dir + "/p.txt", "0 0 0\n");
  expect_one_line_error(test::run_command(quiet_infer() + " query --map " + s.map + " --decoder " + s.decoder +
                                          " --points " + dir + "/p.txt --out " + dir + "/./p.txt"),
                        {"is the input --points"});
  EXPECT_EQ(read_file(dir + "/p.txt"), "0 0 0\n");
  // A folder output that would swallow an input, and a user's own folder.
  expect_one_line_error(test::run_command(quiet_infer() + " localize --map " + s.map + " --decoder " + s.decoder +
                                          " --dataset synth:4:2 --out " + s.out),
                        {"lies inside --out"});
  EXPECT_EQ(read_file(s.map), before);
  write_file_atomic(dir + "/mine/notes.txt", "keep me");
  expect_one_line_error(test::run_command(quiet_infer() + " map --dataset synth:4:2 --out " + dir + "/mine"),
                        {"no higs command wrote"});
  EXPECT_EQ(read_file(dir + "/mine/notes.txt"), "keep me");
}

TEST(ReliabilityCli, UnwritableOutputFailsBeforeAnyWork) {
  const std::string dir = test::temp_dir("rel_unwritable");
  write_file_atomic(dir + "/file", "x");
  // A path below a regular file can never be created.
  const auto r = test::run_command(test::bin("higs_infer") + " map --dataset synth:1:3 --out " + dir + "/file/out");
  expect_one_line_error(r, {"--out", "file/out"});
  EXPECT_EQ(r.output.find("frames"), std::string::npos) << "work started: " << r.output;
  const SmallMap& s = small_map();
  expect_one_line_error(test::run_command(quiet_infer() + " mesh --map " + s.map + " --decoder " + s.decoder + " --out " + dir +
                                          "/file/m.ply"),
                        {"--out"});
}

// kill -9 at seeded moments of a second `map` into the same --out: the
// folder then holds the first run's outputs or the second's, never a mix,
// and no temporaries stay behind once a later run finishes.
TEST(ReliabilityCli, KillDuringMapLeavesOldOrNewOutputs) {
  const std::string dir = test::temp_dir("rel_kill_map");
  torch::manual_seed(0);
  SdfDecoder d;
  save_sdf_decoder(dir + "/decoder.pt", d);
  const std::string cmd = quiet_infer() + " map --dataset synth:4:6 --decoder " + dir + "/decoder.pt --out " + dir + "/out" + kTinyRoom;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run_command(cmd + " --epochs 1").exit_code, 0);
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string old_metrics = read_file(dir + "/out/metrics.json");
  // Moments spread over a whole second run (it maps one epoch more).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> when(0.1 * run_s, 1.2 * run_s);
  int old_kept = 0, new_whole = 0;
  for (int k = 0; k < 4; ++k) {
    char t[32];
    std::snprintf(t, sizeof(t), "%.2f", when(rng));
    test::run_command("timeout -s KILL " + std::string(t) + " " + cmd + " --epochs 2");
    const std::string now = read_file(dir + "/out/metrics.json");
    if (now == old_metrics) {
      ++old_kept;
    } else {
      EXPECT_EQ(load_json_file(dir + "/out/metrics.json")["mapping"]["epochs"], 2) << t;
      ++new_whole;
    }
    for (const char* f : {"map.higs", "mesh.ply", "metrics.json", "config.json", "sdf_slice.png", ".higs-output"}) {
      EXPECT_TRUE(fs::exists(dir + "/out/" + f)) << f << " after kill at " << t << " s";
    }
    // The map in the folder belongs with the metrics beside it.
    EXPECT_EQ(int64_t(fs::file_size(dir + "/out/map.higs")),
              load_json_file(dir + "/out/metrics.json")["map_file_bytes"].get<int64_t>());
  }
  std::printf("  kills: %d left the old outputs, %d came after the new ones were in place\n", old_kept, new_whole);
  ASSERT_EQ(test::run_command(cmd + " --epochs 1").exit_code, 0);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    EXPECT_TRUE(n == "out" || n == "decoder.pt") << "left behind: " << n;
  }
}

// kill -9 during `higs_train decoder` at seeded moments: the weights and
// their sidecar always belong together (old pair or new pair), and --resume
// afterwards ends on the same loss curve as an uninterrupted run.
TEST(ReliabilityCli, KillDuringTrainingThenResumeGivesTheSameCurve) {
  const std::string dir = test::temp_dir("rel_kill_train");
  const std::string tiny = " --set train_decoder.num_scenes=2 --set train_decoder.frames_per_scene=2"
                           " --set train_decoder.width=32 --set train_decoder.height=24"
                           " --set train_decoder.coarse_only_epochs=1 --set train_decoder.checkpoint_every=1"
                           " --set train_decoder.sampling.rays_per_frame=40";
  auto train = [&](const std::string& out, const std::string& extra) {
    return test::bin("higs_train") + " --quiet --threads 1 decoder --feature sdf --out " + out + tiny + extra;
  };
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run_command(train(dir + "/a.pt", " --epochs 4")).exit_code, 0);
  const double full_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Json reference = load_json_file(dir + "/a.json");

  const std::string out = dir + "/b.pt";
  ASSERT_EQ(test::run_command(train(out, " --epochs 1")).exit_code, 0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> when(0.3 * full_s, 0.9 * full_s);
  for (int k = 0; k < 3; ++k) {
    char t[32];
    std::snprintf(t, sizeof(t), "%.2f", when(rng));
    test::run_command("timeout -s KILL " + std::string(t) + " " + train(out, " --epochs 4"));
    const Json side = load_json_file(dir + "/b.json");
    EXPECT_EQ(side["weights_file_hash"].get<std::string>(), cli::weights_file_hash(out)) << "torn pair at " << t;
    EXPECT_NO_THROW(load_sdf_decoder(out));
  }
  ASSERT_EQ(test::run_command(train(out, " --epochs 4 --resume")).exit_code, 0);
  const Json resumed = load_json_file(dir + "/b.json");
  ASSERT_EQ(resumed["loss_history"].size(), reference["loss_history"].size());
  for (size_t e = 0; e < resumed["loss_history"].size(); ++e) {
    const double a = reference["loss_history"][e].get<double>(), b = resumed["loss_history"][e].get<double>();
    EXPECT_NEAR(a, b, 1e-9 * std::max(1.0, std::abs(a))) << "epoch " << e;
  }
  std::printf("  uninterrupted run %.1f s; resumed from epoch %d after 3 kills; final loss %.6g vs %.6g\n", full_s,
              resumed["resumed_from_epoch"].get<int>(), resumed["final_metrics"]["loss"].get<double>(),
              reference["final_metrics"]["loss"].get<double>());
}

}  // namespace
}  // namespace higs
