// Umeyama alignment, ATE and RPE on synthetic trajectories with known
// answers, and against evo's saved results on KITTI-00 (shared data).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "core/base/error.h"
#include "core/geometry/trajectory.h"
#include "core/geometry/trajectory_metrics.h"
#include "support/test_util.h"
#include "support/trajectory_fixtures.h"

namespace higs {
namespace {

using test::pose;
using test::random_path;

TEST(ErrorStats, KnownValues) {
  const ErrorStats s = compute_error_stats({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(compute_error_stats({5.0, 1.0, 3.0}).median, 3.0);
}

TEST(Umeyama, RecoversSimilarityAndRejectsReflection) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd src(3, 50);
  for (int i = 0; i < 50; ++i) src.col(i) = Eigen::Vector3d(g(rng), g(rng), g(rng));
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(3, -1, 2);
  const Eigen::Matrix3Xd dst = ((1.7 * R) * src).colwise() + t;
  const Similarity3 sim = umeyama_alignment(src, dst, true);
  EXPECT_LT((sim.R - R).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((sim.t - t).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(sim.scale, 1.7, 1e-12);
  const Similarity3 rigid = umeyama_alignment(src, (R * src).colwise() + t, false);
  EXPECT_DOUBLE_EQ(rigid.scale, 1.0);
  EXPECT_LT((rigid.R - R).cwiseAbs().maxCoeff(), 1e-12);
  // A mirrored target must still give a proper rotation.
  Eigen::Matrix3Xd mirrored = src;
  mirrored.row(2) *= -1.0;
  EXPECT_NEAR(umeyama_alignment(src, mirrored, false).R.determinant(), 1.0, 1e-12);
  EXPECT_THROW(umeyama_alignment(src, dst.leftCols(10), false), Error);
}

TEST(Ate, ZeroAfterAlignmentAndExactWithout) {
  const std::vector<Eigen::Matrix4d> ref = random_path(40, 2);
  const Eigen::Matrix4d G = pose({0.3, -0.2, 1.0}, {5, -2, 1});
  std::vector<Eigen::Matrix4d> est, scaled;
  for (const auto& T : ref) {
    est.push_back(G * T);
    Eigen::Matrix4d S = G * T;
    S.topRightCorner<3, 1>() *= 0.5;
    scaled.push_back(S);
  }
  const AteResult se3 = compute_ate(ref, est, AlignMode::kSe3);
  EXPECT_LT(se3.translation_m.max, 1e-9);
  EXPECT_LT(se3.rotation_deg.max, 1e-6);
  EXPECT_GT(compute_ate(ref, scaled, AlignMode::kSe3).translation_m.rmse, 0.1);
  const AteResult sim3 = compute_ate(ref, scaled, AlignMode::kSim3);
  EXPECT_LT(sim3.translation_m.max, 1e-9);
  EXPECT_NEAR(sim3.alignment.scale, 2.0, 1e-9);

  // Without alignment: a pure 0.1 m offset in x gives exactly 0.1 m error.
  std::vector<Eigen::Matrix4d> shifted = ref;
  for (auto& T : shifted) T(0, 3) += 0.1;
  const AteResult none = compute_ate(ref, shifted, AlignMode::kNone);
  EXPECT_NEAR(none.translation_m.rmse, 0.1, 1e-12);
  EXPECT_NEAR(none.translation_m.std, 0.0, 1e-12);
  EXPECT_NEAR(none.rotation_deg.max, 0.0, 1e-9);
  EXPECT_EQ(parse_align_mode("sim3", "ate.align"), AlignMode::kSim3);
  EXPECT_THROW(parse_align_mode("affine", "ate.align"), Error);
  EXPECT_THROW(compute_ate(ref, std::vector<Eigen::Matrix4d>(3), AlignMode::kNone), Error);
}

TEST(Rpe, PairSelection) {
  // Straight line with 1 m steps.
  std::vector<Eigen::Matrix4d> line;
  for (int i = 0; i < 35; ++i) line.push_back(pose({0, 0, 0}, {double(i), 0, 0}));
  RpeConfig c;
  c.delta = 10;
  c.delta_unit = "frames";
  using Pairs = std::vector<std::pair<size_t, size_t>>;
  EXPECT_EQ(rpe_pairs(line, c), (Pairs{{0, 10}, {10, 20}, {20, 30}}));
  c.all_pairs = true;
  EXPECT_EQ(rpe_pairs(line, c).size(), 25u);
  c.delta_unit = "m";
  c.all_pairs = false;
  EXPECT_EQ(rpe_pairs(line, c), (Pairs{{10, 20}, {20, 30}}));
  c.all_pairs = true;
  c.delta = 9.6;  // closest path length is 10 m (within 10 %)
  const Pairs all = rpe_pairs(line, c);
  // Starts 0..24 reach 10 m; start 25 reaches only 9 m, still within 0.96 m.
  ASSERT_EQ(all.size(), 26u);
  EXPECT_EQ(all.front(), (std::pair<size_t, size_t>{0, 10}));
  EXPECT_EQ(all.back(), (std::pair<size_t, size_t>{25, 34}));
  c.rel_tol = 0.01;  // 0.4 m off is now too far
  EXPECT_TRUE(rpe_pairs(line, c).empty());
  c.delta_unit = "s";
  EXPECT_THROW(rpe_pairs(line, c), Error);
}

TEST(Rpe, KnownDriftAndRigidInvariance) {
  const std::vector<Eigen::Matrix4d> ref = random_path(30, 3);
  // Estimate: every step carries an extra 2 cm forward and 0.5 degree yaw.
  const Eigen::Matrix4d drift = pose({0, 0, 0.5 * M_PI / 180}, {0.02, 0, 0});
  std::vector<Eigen::Matrix4d> est = {ref[0]};
  for (size_t i = 1; i < ref.size(); ++i) {
    est.push_back(est.back() * (ref[i - 1].inverse() * ref[i]) * drift);
  }
  RpeConfig c;
  c.delta = 1;
  c.all_pairs = true;
  const RpeResult r = compute_rpe(ref, est, c);
  ASSERT_EQ(r.pairs.size(), 29u);
  // E = (Q_i^-1 Q_j)^-1 P_i^-1 P_j = drift for one-step pairs.
  EXPECT_NEAR(r.translation_m.max, 0.02, 1e-12);
  EXPECT_NEAR(r.translation_m.min, 0.02, 1e-12);
  EXPECT_NEAR(r.rotation_deg.mean, 0.5, 1e-9);
  // A global rigid motion of the estimate changes nothing.
  const Eigen::Matrix4d G = pose({1, 2, 3}, {4, 5, 6});
  std::vector<Eigen::Matrix4d> moved;
  for (const auto& T : est) moved.push_back(G * T);
  EXPECT_NEAR(compute_rpe(ref, moved, c).translation_m.rmse, r.translation_m.rmse, 1e-9);
  const RpeConfig back = RpeConfig::from_json(c.to_json(), "rpe");
  EXPECT_EQ(back.all_pairs, true);
  EXPECT_THROW(RpeConfig::from_json({{"delta", 1.5}}, "rpe"), Error);
  EXPECT_THROW(RpeConfig::from_json({{"step", 1}}, "rpe"), Error);
}

// --- evo's saved results -----------------------------------------------------
// The res_files/*.zip archives hold their entries uncompressed ("stored"), so
// the entry is read from the zip structure directly. A compressed entry falls
// back to python3's zipfile module (python3 is part of the base system).
std::string read_zip_entry(const std::string& zip_path, const std::string& name) {
  std::ifstream in(zip_path, std::ios::binary);
  if (!in) throw Error("cannot open '" + zip_path + "'");
  const std::string z((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto u16 = [&](size_t o) { return size_t(uint8_t(z.at(o))) | size_t(uint8_t(z.at(o + 1))) << 8; };
  auto u32 = [&](size_t o) { return u16(o) | u16(o + 2) << 16; };
  // End of central directory record: signature 0x06054b50, scanned from the back.
  size_t eocd = std::string::npos;
  for (size_t o = z.size() >= 22 ? z.size() - 22 : 0; o != size_t(-1); --o) {
    if (u32(o) == 0x06054b50) {
      eocd = o;
      break;
    }
  }
  if (eocd == std::string::npos) throw Error("'" + zip_path + "' is not a zip file");
  size_t p = u32(eocd + 16);
  for (size_t k = 0, n = u16(eocd + 10); k < n; ++k) {
    if (u32(p) != 0x02014b50) throw Error("'" + zip_path + "': bad central directory");
    const size_t method = u16(p + 10), size = u32(p + 20), name_len = u16(p + 28);
    const size_t local = u32(p + 42);
    if (z.compare(p + 46, name_len, name) == 0) {
      if (method == 0) return z.substr(local + 30 + u16(local + 26) + u16(local + 28), size);
      const std::string cmd = "python3 -c \"import sys,zipfile; sys.stdout.write(zipfile.ZipFile("
                              "sys.argv[1]).read(sys.argv[2]).decode())\" '" + zip_path + "' '" +
                              name + "'";
      std::string out;
      if (FILE* f = popen(cmd.c_str(), "r")) {
        char buf[4096];
        for (size_t got; (got = fread(buf, 1, sizeof(buf), f)) > 0;) out.append(buf, got);
        if (pclose(f) == 0) return out;
      }
      throw Error("cannot inflate '" + name + "' from '" + zip_path + "' with python3");
    }
    p += 46 + name_len + u16(p + 30) + u16(p + 32);
  }
  throw Error("'" + zip_path + "' has no entry '" + name + "'");
}

void expect_stats_match(const ErrorStats& s, const nlohmann::json& ref, const char* what) {
  double worst_rel = 0;
  for (const char* key : {"rmse", "mean", "median", "std", "min", "max", "sse"}) {
    const double mine = s.to_json()[key].get<double>();
    const double theirs = ref.at(key).get<double>();
    EXPECT_NEAR(mine, theirs, 1e-6 * std::abs(theirs)) << what << " " << key;
    worst_rel = std::max(worst_rel, std::abs(mine - theirs) / std::abs(theirs));
  }
  std::printf("%-20s n=%zu rmse %.6f (evo %.6f) mean %.6f (evo %.6f) median %.6f (evo %.6f) "
              "max %.6f (evo %.6f), worst relative difference %.1e\n",
              what, s.count, s.rmse, ref.at("rmse").get<double>(), s.mean,
              ref.at("mean").get<double>(), s.median, ref.at("median").get<double>(), s.max,
              ref.at("max").get<double>(), worst_rel);
}

TEST(EvoReference, Kitti00ApeAndRpeMatchSavedResults) {
  HIGS_REQUIRE_DATA(dir, "evo-trajectories/data");
  const Trajectory gt = read_kitti_trajectory(dir + "/KITTI_00_gt.txt");
  ASSERT_EQ(gt.size(), 4541u);
  for (const char* name : {"ORB", "SPTAM"}) {
    const std::string lower = std::string(name) == "ORB" ? "orb" : "sptam";
    const Trajectory est = read_kitti_trajectory(dir + "/KITTI_00_" + name + ".txt");
    ASSERT_EQ(est.size(), gt.size());

    const auto ape_ref = nlohmann::json::parse(
        read_zip_entry(dir + "/res_files/" + lower + "_ape.zip", "stats.json"));
    const AteResult ate = compute_ate(gt.T_world_sensor, est.T_world_sensor, AlignMode::kSe3);
    expect_stats_match(ate.translation_m, ape_ref, (std::string(name) + " APE (m)").c_str());

    // evo_rpe kitti gt est --delta 10 --delta_unit m (consecutive pairs).
    const auto rpe_ref = nlohmann::json::parse(
        read_zip_entry(dir + "/res_files/" + lower + "_rpe.zip", "stats.json"));
    RpeConfig c;
    c.delta = 10;
    c.delta_unit = "m";
    const RpeResult rpe = compute_rpe(gt.T_world_sensor, est.T_world_sensor, c);
    expect_stats_match(rpe.translation_m, rpe_ref, (std::string(name) + " RPE 10 m (m)").c_str());
  }
}

}  // namespace
}  // namespace higs
