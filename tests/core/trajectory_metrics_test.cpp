// Umeyama alignment, ATE and RPE on synthetic trajectories with known
// answers, and against evo's saved results on KITTI-00 (shared data).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "core/error.h"
#include "core/trajectory.h"
#include "core/trajectory_metrics.h"
#include "test_util.h"

namespace higs {
namespace {

Eigen::Matrix4d pose(const Eigen::Vector3d& axis_angle, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const double a = axis_angle.norm();
  if (a > 0) T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, axis_angle / a).toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

// A wiggly seeded path of n poses.
std::vector<Eigen::Matrix4d> random_path(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Matrix4d> out;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (size_t i = 0; i < n; ++i) {
    out.push_back(T);
    T = T * pose({0.05 * g(rng), 0.05 * g(rng), 0.1 * g(rng)}, {1.0 + 0.1 * g(rng), 0.1 * g(rng),
                                                                0.1 * g(rng)});
  }
  return out;
}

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
  ASSERT_EQ(all.size(), 25u);
  EXPECT_EQ(all.front(), (std::pair<size_t, size_t>{0, 10}));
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

TEST(TrajectoryIo, TumRoundTripKittiEurocAndErrors) {
  const std::string dir = test::temp_dir("traj_io");
  Trajectory t;
  const std::vector<Eigen::Matrix4d> path = random_path(5, 4);
  for (size_t i = 0; i < path.size(); ++i) {
    t.timestamps_s.push_back(1305031102.175304 + 0.033 * i);
    t.T_world_sensor.push_back(path[i]);
  }
  write_tum_trajectory(dir + "/t.txt", t);
  const Trajectory r = read_tum_trajectory(dir + "/t.txt");
  ASSERT_EQ(r.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(r.timestamps_s[i], t.timestamps_s[i], 1e-6);
    EXPECT_LT((r.T_world_sensor[i] - path[i]).cwiseAbs().maxCoeff(), 1e-9);
  }

  std::ofstream(dir + "/k.txt") << "1 0 0 1.5 0 1 0 2 0 0 1 3\n0 -1 0 0 1 0 0 0 0 0 1 0\n";
  std::ofstream(dir + "/times.txt") << "0.0\n1.0e-1\n";
  const Trajectory k = read_kitti_trajectory(dir + "/k.txt", dir + "/times.txt");
  ASSERT_EQ(k.size(), 2u);
  EXPECT_DOUBLE_EQ(k.T_world_sensor[0](1, 3), 2.0);
  EXPECT_DOUBLE_EQ(k.T_world_sensor[1](0, 1), -1.0);
  EXPECT_DOUBLE_EQ(k.timestamps_s[1], 0.1);

  std::ofstream(dir + "/gt.csv")
      << "#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z, v_x\n"
      << "1403715524907143168,1,2,3,0.7071067811865476,0,0,0.7071067811865476,0\n";
  const Trajectory e = read_euroc_groundtruth(dir + "/gt.csv");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e.timestamps_s[0], 1403715524.907143168, 1e-6);
  EXPECT_NEAR(e.T_world_sensor[0](1, 0), 1.0, 1e-12);  // 90 degrees about z
  EXPECT_DOUBLE_EQ(e.T_world_sensor[0](2, 3), 3.0);

  std::ofstream(dir + "/bad.txt") << "# header\n0 0 0 0 0 0 0 1\n1 0 0 x 0 0 0 1\n";
  try {
    read_tum_trajectory(dir + "/bad.txt");
    FAIL() << "malformed line accepted";
  } catch (const Error& err) {
    const std::string msg = err.what();
    EXPECT_NE(msg.find("bad.txt"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 3"), std::string::npos) << msg;
  }
  std::ofstream(dir + "/short.txt") << "0 0 0 0 0 0 1\n";
  EXPECT_THROW(read_tum_trajectory(dir + "/short.txt"), Error);
  EXPECT_THROW(read_kitti_trajectory(dir + "/k.txt", dir + "/bad.txt"), Error);
  EXPECT_THROW(read_tum_trajectory(dir + "/missing.txt"), Error);
}

TEST(TrajectoryIo, AssociateGreedyByTimeDifference) {
  const std::vector<double> a = {0.0, 1.0, 2.0, 3.0};
  const std::vector<double> b = {0.005, 1.02, 1.995, 2.004, 10.0};
  using Pairs = std::vector<std::pair<size_t, size_t>>;
  EXPECT_EQ(associate_timestamps(a, b, 0.01), (Pairs{{0, 0}, {2, 2}, {3, 3}}));
  // 2.004 is closer to 2.0 than 1.995 is (0.004 vs 0.005): 2 takes it first.
  EXPECT_EQ(associate_timestamps({2.0}, {1.995, 2.004}, 0.01), (Pairs{{0, 1}}));
  EXPECT_EQ(associate_timestamps(a, {1.0, 2.0}, 0.01, 1.0), (Pairs{{2, 0}, {3, 1}}));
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
  for (const char* key : {"rmse", "mean", "median", "std", "min", "max", "sse"}) {
    const double mine = s.to_json()[key].get<double>();
    const double theirs = ref.at(key).get<double>();
    EXPECT_NEAR(mine, theirs, 1e-3 * std::abs(theirs)) << what << " " << key;
  }
  std::printf("%-24s rmse %.6f (evo %.6f)  mean %.6f (evo %.6f)  max %.6f (evo %.6f)  n=%zu\n",
              what, s.rmse, ref.at("rmse").get<double>(), s.mean, ref.at("mean").get<double>(),
              s.max, ref.at("max").get<double>(), s.count);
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

TEST(EvoReference, ReadsAllTrajectoryFormats) {
  HIGS_REQUIRE_DATA(dir, "evo-trajectories/data");
  const Trajectory tum = read_tum_trajectory(dir + "/freiburg1_xyz-groundtruth.txt");
  EXPECT_EQ(tum.size(), 3000u);
  const Trajectory est = read_tum_trajectory(dir + "/freiburg1_xyz-rgbdslam.txt");
  const auto [a, b] = associate(tum, est, 0.01);
  EXPECT_GT(a.size(), est.size() / 2);
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_LT(std::abs(a.timestamps_s[i] - b.timestamps_s[i]), 0.01);
  }
  const Trajectory euroc = read_euroc_groundtruth(dir + "/V102_groundtruth.csv");
  EXPECT_EQ(euroc.size(), 16702u);
  const Trajectory kitti =
      read_kitti_trajectory(dir + "/KITTI_00_gt.txt", dir + "/KITTI_00_gt_times.txt");
  EXPECT_EQ(kitti.timestamps_s.size(), 4541u);
  EXPECT_GT(kitti.timestamps_s.back(), kitti.timestamps_s.front());
}

}  // namespace
}  // namespace higs
