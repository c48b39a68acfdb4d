// Submap alignment benchmark (the paper's Table 4, Table 8 and Fig.
// submap_alignment on our data): maps of several submaps whose true poses
// are known, every submap but the first moved by a random error of fixed
// size, then aligned by
//   full          Algorithm 2: latent l=1 (45), latent l=2 (45), SDF (10)
//   coarse+fine   latent l=1 (50), latent l=2 (50)        (Table 8)
//   coarse only   latent l=1 (100)                         (Table 8)
//   prediction    decoded-SDF cost for all 100 iterations (MIPS-Fusion /
//                 Vox-Fusion++ style)
//   icp           PCL GICP of each submap's surface points to the submaps
//                 before it, 100 iterations, correspondence cut-off (the
//                 robust kernel) from the expected error
// All neural variants use the same trust region, its radius from the
// initial error. Reported per method and error: time, rotation / translation
// error against the true poses (mean, median; per moved submap), success
// (< 2 deg and < 5 cm; bunny < 2 deg and < 5 mm) and, for one trial per
// setting, the Chamfer-L1 of the fused mesh.
//
// Scenes:
//   synth:<seed>  held-out synthetic rooms split by the SLAM run into 3-5
//                 submaps (10 keyframes each), mapped from the exact poses
//                 (--room-poses gt, kind "synth": the true submap poses are
//                 exact) or by local SLAM on the drifting simulated odometry
//                 (--room-poses slam, kind "synth-slam": a submap's true
//                 pose is its anchor keyframe's estimate corrected by that
//                 keyframe's error; drift inside a submap bends its content,
//                 which no rigid alignment undoes);
//   bunny         the ten Stanford range scans, one submap each, true poses
//                 from bun.conf (p_world = R(q)^T p_scan + t). The scans are
//                 mapped scaled by 20 so that the room-trained decoder and
//                 the default grid apply: 0.5 m / 0.1 m voxels are 2.5 cm /
//                 5 mm on the bunny; errors are reported in bunny metres;
//   7-scenes      the redkitchen frames mapped from their poses (mapping
//                 only) into 2-3 submaps.
#include <spdlog/spdlog.h>

#include <Eigen/Geometry>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/base/error.h"
#include "core/data/open_dataset.h"
#include "core/data/synth_dataset.h"
#include "core/geometry/eigen_bridge.h"
#include "core/io/ply_io.h"
#include "core/mesh/mesh_metrics.h"
#include "core/viz/box_plot.h"
#include "models/encoders/sdf_encoder.h"
#include "models/fields/sdf_map_io.h"
#include "models/fields/sdf_map_mesh.h"
#include "slam/alignment/submap_alignment.h"
#include "slam/alignment/submap_icp.h"
#include "slam/mapping/sdf_map_run.h"
#include "slam/sdf/ray_bank.h"
#include "slam/system/slam_run.h"

namespace {

using higs::Json;
using Pose = Eigen::Matrix4d;

struct Options {
  higs::bench::BenchOptions bench;
  std::vector<uint64_t> seeds{0, 1, 3};
  int64_t frames = 100;
  int trials = 10;
  std::vector<std::string> errors{"1:0.1", "3:0.15", "5:0.2", "10:0.25", "15:0.4"};
  std::string bunny = "auto";
  std::string kitchen = "auto";
  std::string decoder;
  std::string plots = "bench_align_plots";
  double mesh_voxel_m = 0.04;
  int chamfer_trials = 1;
  bool rooms = true;
  std::string room_poses = "gt";  // "gt": submaps mapped from exact poses; "slam": local SLAM
  double bunny_scale = 20.0;  // the bunny is mapped in units of 1/bunny_scale m
  std::string keep_maps;  // folder for the scenes' maps at true poses and each level's first start
  std::vector<std::string> bunny_errors{"1:0.005", "3:0.0075", "5:0.01", "10:0.0125", "15:0.02"};
};

struct Scene {
  std::string name, kind;  // kind: "synth", "bunny", "7-scenes"
  higs::SdfMap map;
  std::vector<Pose> truth;
  std::vector<Eigen::Matrix3Xf> clouds;  // ICP: surface points per submap, own frame
  std::optional<higs::TriangleMesh> gt_mesh;
  torch::Tensor region;  // observed points (world) for the mesh metrics
  double metres_per_unit = 1.0;
  double success_m = 0.05;
};

struct ErrorLevel {
  double deg = 0, m = 0;  // metres of the real scene
  std::string label() const {
    char b[48];
    std::snprintf(b, sizeof(b), "%g deg / %g m", deg, m);
    return b;
  }
};

std::vector<std::string> kMethods{"full", "coarse+fine", "coarse only", "prediction", "icp"};
// --align-config: a JSON object whose keys override every neural method's config.
Json g_overrides = Json::object();

higs::SdfDecoder decoder_of(const Options& o) {
  return higs::load_sdf_decoder(o.decoder.empty() ? higs::cli::default_weights_path("sdf_decoder.pt") : o.decoder);
}

// A list of frames as a Dataset (the bunny scans).
class FrameList : public higs::Dataset {
 public:
  FrameList(std::string name, std::vector<higs::Frame> frames) : name_(std::move(name)), frames_(std::move(frames)) {}
  std::string name() const override { return name_; }
  int64_t size() const override { return int64_t(frames_.size()); }
  higs::SensorKind sensor() const override { return higs::SensorKind::kLidar; }
  higs::Frame frame(int64_t i) const override { return frames_.at(size_t(i)); }

 private:
  std::string name_;
  std::vector<higs::Frame> frames_;
};

Eigen::Matrix3Xf tensor_to_cloud(const torch::Tensor& p) {
  const auto q = p.to(torch::kFloat32).contiguous();
  Eigen::Matrix3Xf c(3, q.size(0));
  std::memcpy(c.data(), q.data_ptr<float>(), sizeof(float) * size_t(q.numel()));
  return c;
}

void add_clouds(Scene& s) {
  for (size_t u = 0; u < s.map.submaps.size(); ++u) {
    s.clouds.push_back(tensor_to_cloud(higs::submap_surface_points(s.map.submaps[u], 20000, u)));
  }
}

// --- synthetic rooms -------------------------------------------------------

Scene synth_scene(uint64_t seed, const Options& o) {
  higs::SynthDatasetConfig sc;
  sc.seed = seed;
  sc.frames = o.frames;
  sc.features = false;
  sc.utterances = false;
  const higs::SynthDataset ds(sc);
  higs::SlamRunConfig c;
  c.mesh_voxel_m = 0.05;
  const bool exact = o.room_poses == "gt";
  c.slam.track_frames = !exact;
  const higs::SlamRunResult r = higs::run_slam(ds, decoder_of(o), c, exact ? "gt" : "dataset");
  Scene s;
  s.name = "synth:" + std::to_string(seed);
  s.kind = exact ? "synth" : "synth-slam";
  s.map = r.map;
  // True pose of submap u: its anchor keyframe k0 was estimated at T_hat_k0
  // and really sat at T_k0, so the submap's content belongs at
  // T_k0 T_hat_k0^-1 T_hat_u. Gauge: submap 0 keeps its estimate.
  const auto& gt = ds.ground_truth()->T_world_sensor;
  std::vector<Pose> truth(size_t(s.map.num_submaps()));
  std::vector<bool> seen(truth.size(), false);
  for (const auto& f : r.frames) {
    const size_t u = size_t(f.submap);
    if (!f.keyframe || seen[u]) continue;
    seen[u] = true;
    truth[u] = gt[size_t(f.index)] * f.T_world_sensor.inverse() * s.map.submaps[u].field->T_world_submap();
  }
  const Pose gauge = s.map.submaps[0].field->T_world_submap() * truth[0].inverse();
  for (auto& T : truth) T = gauge * T;
  s.truth = truth;
  s.gt_mesh = ds.ground_truth()->mesh;
  // The mesh region in the gauge frame: depth points at their true poses.
  higs::RayBank bank(0.1, 8.0);
  for (int64_t i = 0; i < ds.size(); i += 2) {
    higs::Frame f = ds.frame(i);
    f.T_world_sensor = gauge * f.T_world_sensor;
    bank.add_frame(f);
  }
  s.region = bank.surface_points(200000, 1);
  if (!gauge.isApprox(Pose::Identity(), 1e-9)) {
    // The ground-truth mesh is in the world frame: move it into the gauge.
    const auto G = higs::to_tensor(gauge, torch::kFloat32);
    auto& v = s.gt_mesh->vertices;
    v = torch::addmm(G.slice(0, 0, 3).select(1, 3), v, G.slice(0, 0, 3).slice(1, 0, 3).t());
  }
  add_clouds(s);
  std::printf("%s: %d submaps from %lld frames, SLAM ATE %.2f cm\n", s.name.c_str(), s.map.num_submaps(),
              static_cast<long long>(o.frames), 100 * r.metrics["ate"]["translation_m"]["rmse"].get<double>());
  return s;
}

// --- Stanford bunny --------------------------------------------------------

constexpr double kBunnySensorHeight = 10.0;  // scaled metres

Scene bunny_scene(const std::string& dir, const Options& o) {
  const std::string conf = dir + "/data/bun.conf";
  std::ifstream in(conf);
  if (!in) throw higs::Error("bench_align: cannot read '" + conf + "'");
  Scene s;
  s.name = "bunny";
  s.kind = "bunny";
  s.metres_per_unit = 1.0 / o.bunny_scale;
  s.success_m = 0.005;
  higs::SdfMapRunConfig mc;
  mc.mesh_voxel_m = 0.02;
  // Free-space samples only over the last metres before the object.
  mc.mapping.sampling.min_depth_m = kBunnySensorHeight - 1.0;
  mc.mapping.sampling.max_depth_m = kBunnySensorHeight + 10.0;
  const auto encoders = higs::load_sdf_encoders(higs::cli::sdf_encoder_dir_or_shipped("", 2), 2);
  const higs::SdfDecoder decoder = decoder_of(o);
  std::string line;
  std::vector<torch::Tensor> world_points;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag, file;
    double t[3], q[4];
    if (!(ls >> tag) || tag != "bmesh") continue;
    ls >> file >> t[0] >> t[1] >> t[2] >> q[0] >> q[1] >> q[2] >> q[3];
    // bun.conf: p_world = R(q)^T p_scan + t (the data set's README).
    const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    Pose T = Pose::Identity();
    T.topLeftCorner<3, 3>() = quat.normalized().toRotationMatrix().transpose();
    T.topRightCorner<3, 1>() = o.bunny_scale * Eigen::Vector3d(t[0], t[1], t[2]);
    const auto points = higs::read_ply(dir + "/data/" + file).vertices * o.bunny_scale;
    // The scanner (a Cyberware line scanner, near-parallel rays) looked
    // along -z of the scan frame (97 % of the surface normals there point to
    // +z): rays from a virtual sensor kBunnySensorHeight above the scan's
    // top, far enough that no ray grazes through the object (from 1.5 m the
    // rays at the rim were 45 deg oblique and carved through the bunny).
    const auto c = points.mean(0);
    const Eigen::Vector3d origin(c[0].item<double>(), c[1].item<double>(),
                                 points.select(1, 2).max().item<double>() + kBunnySensorHeight);
    higs::Frame f;
    f.sensor = higs::SensorKind::kLidar;
    f.source = file;
    f.T_world_sensor.topRightCorner<3, 1>() = origin;
    f.points = points - torch::tensor({origin.x(), origin.y(), origin.z()}).to(torch::kFloat32);
    const FrameList one(file, {f});
    higs::SdfMapRunResult r = higs::run_sdf_mapping(one, decoder, mc, encoders);
    const auto& field = r.map.submaps[0].field;
    s.map.submaps.push_back({higs::SdfField(field->grid(), decoder, T), r.map.submaps[0].observed});
    s.truth.push_back(T);
    const auto Tt = higs::to_tensor(T, torch::kFloat32);
    world_points.push_back(torch::addmm(Tt.slice(0, 0, 3).select(1, 3), points, Tt.slice(0, 0, 3).slice(1, 0, 3).t()));
    std::printf("bunny: %s mapped (%lld points, %.1f s)\n", file.c_str(), static_cast<long long>(points.size(0)),
                r.metrics["time_s"].get<double>());
  }
  if (s.map.num_submaps() < 2) throw higs::Error("bench_align: fewer than two scans in '" + conf + "'");
  higs::TriangleMesh gt = higs::read_ply(dir + "/reconstruction/bun_zipper.ply");
  gt.vertices = gt.vertices * o.bunny_scale;
  s.gt_mesh = gt;
  s.region = higs::subsample_rows(torch::cat(world_points), 200000, 1);
  add_clouds(s);
  return s;
}

// --- 7-Scenes ---------------------------------------------------------------

Scene kitchen_scene(const std::string& dir, const Options& o) {
  const auto ds = higs::open_dataset("7scenes:" + dir);
  higs::SlamRunConfig c;
  c.mesh_voxel_m = 0.05;
  c.slam.track_frames = false;  // mapped from the data set's poses
  c.slam.submaps.keyframes_per_submap = 7;
  const higs::SlamRunResult r = higs::run_slam(*ds, decoder_of(o), c, "gt");
  Scene s;
  s.name = "7-scenes";
  s.kind = "7-scenes";
  s.map = r.map;
  for (const auto& sm : s.map.submaps) s.truth.push_back(sm.field->T_world_submap());
  add_clouds(s);
  std::printf("7-scenes: %d submaps from %lld frames\n", s.map.num_submaps(), static_cast<long long>(ds->size()));
  return s;
}

// --- alignment runs -----------------------------------------------------------

std::string file_stem(std::string name) {
  for (char& ch : name) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return name;
}

double trust_radius(const ErrorLevel& e, const Scene& s) {
  // ||(1 unit * omega, v)|| of the initial error, with a quarter to spare.
  return 1.25 * std::hypot(e.deg * M_PI / 180.0, e.m / s.metres_per_unit);
}

higs::SubmapAlignmentConfig method_config(const std::string& method, double radius) {
  higs::SubmapAlignmentConfig c;
  if (!g_overrides.empty()) {
    Json j = c.to_json();
    j.merge_patch(g_overrides);
    c = higs::SubmapAlignmentConfig::from_json(j, "align");
  }
  c.trust_region.radius_m = radius;
  if (method == "coarse+fine") {
    c.level_iterations = {50, 50};
    c.final_stage = "none";
  } else if (method == "coarse only") {
    c.levels = {1};
    c.level_iterations = {100};
    c.level_learning_rates = {1e-2};
    c.final_stage = "none";
  } else if (method == "prediction") {
    c.levels.clear();
    c.level_iterations.clear();
    c.level_learning_rates.clear();
    c.final_iterations = 100;
    c.final_learning_rate = 5e-3;
  }
  return c;
}

struct RunResult {
  std::vector<Pose> aligned;
  double time_s = 0;
};

RunResult run_method(const std::string& method, const Scene& s, const higs::SdfMap& start,
                     const std::vector<Pose>& init, double radius) {
  RunResult r;
  if (method == "icp") {
    higs::IcpConfig c;
    c.method = "gicp";
    c.voxel_m = 0.04;
    c.max_correspondence_m = std::max(0.1, 1.5 * radius);
    c.max_iterations = 100;
    const higs::SubmapIcpResult icp = higs::align_submaps_icp(s.clouds, init, c);
    r.aligned = icp.aligned;
    r.time_s = icp.time_s;
  } else {
    const higs::SubmapAlignmentResult a = higs::align_submaps(start, method_config(method, radius));
    r.aligned = a.aligned;
    r.time_s = a.time_s;
  }
  return r;
}

struct Cell {  // one (scene kind, error level, method)
  std::vector<double> time_s, rot_deg, trans_m, chamfer_m;
  int success = 0, total = 0;
};

double mean_of(const std::vector<double>& v) {
  double a = 0;
  for (double x : v) a += x;
  return v.empty() ? NAN : a / double(v.size());
}
double median_of(const std::vector<double>& v) { return v.empty() ? NAN : higs::bench::median(v); }

void run_scene(const Scene& s, const std::vector<ErrorLevel>& levels, const Options& o,
               std::map<std::string, std::map<size_t, std::map<std::string, Cell>>>& cells, Json& out) {
  const int S = s.map.num_submaps();
  Json scene_json = {{"name", s.name}, {"kind", s.kind}, {"submaps", S}, {"runs", Json::array()}};
  for (size_t li = 0; li < levels.size(); ++li) {
    const ErrorLevel& e = levels[li];
    const double radius = trust_radius(e, s);
    for (int trial = 0; trial < o.trials; ++trial) {
      // Perturbation: submaps 1.. each turned by e.deg about a random axis
      // and moved by e.m in a random direction (their own frames).
      uint64_t name_hash = 1469598103934665603ULL;  // FNV-1a: the same seeds on every platform
      for (char ch : s.name) name_hash = (name_hash ^ uint64_t(uint8_t(ch))) * 1099511628211ULL;
      std::mt19937_64 rng(name_hash ^ (1000003ULL * li + 7919ULL * uint64_t(trial)));
      std::normal_distribution<double> n01(0, 1);
      std::vector<Pose> init = s.truth;
      for (int u = 1; u < S; ++u) {
        Eigen::Vector3d axis(n01(rng), n01(rng), n01(rng)), dir(n01(rng), n01(rng), n01(rng));
        Pose D = Pose::Identity();
        D.topLeftCorner<3, 3>() = Eigen::AngleAxisd(e.deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
        D.topRightCorner<3, 1>() = (e.m / s.metres_per_unit) * dir.normalized();
        init[size_t(u)] = s.truth[size_t(u)] * D;
      }
      const higs::SdfMap start = higs::with_submap_poses(s.map, init);
      if (!o.keep_maps.empty() && trial == 0) {
        const std::string stem = o.keep_maps + "/" + file_stem(s.name);
        if (li == 0) higs::save_sdf_map(stem + "_true.higs", s.map);
        higs::save_sdf_map(stem + "_start_" + std::to_string(li) + ".higs", start);
      }
      for (const auto& method : kMethods) {
        const RunResult r = run_method(method, s, start, init, radius);
        Cell& cell = cells[s.kind][li][method];
        cell.time_s.push_back(r.time_s);
        Json errs = Json::array();
        for (int u = 1; u < S; ++u) {
          const higs::PoseChange d = higs::pose_change(s.truth[size_t(u)], r.aligned[size_t(u)]);
          const double t_m = d.translation_m * s.metres_per_unit;
          cell.rot_deg.push_back(d.rotation_deg);
          cell.trans_m.push_back(t_m);
          cell.success += d.rotation_deg < 2.0 && t_m < s.success_m;
          cell.total += 1;
          errs.push_back({d.rotation_deg, t_m});
        }
        Json run = {{"error", {e.deg, e.m}}, {"trial", trial}, {"method", method},
                    {"time_s", r.time_s}, {"errors_deg_m", errs}};
        if (trial < o.chamfer_trials && s.gt_mesh) {
          higs::MarchingCubesConfig mc;
          // Rooms at --mesh-voxel; the bunny at 2 mm (its scaled units).
          mc.voxel_size_m = s.kind == "bunny" ? 0.002 / s.metres_per_unit : o.mesh_voxel_m;
          const auto mesh = higs::extract_sdf_map_mesh(higs::with_submap_poses(s.map, r.aligned), mc);
          higs::MeshMetricsConfig metrics;
          metrics.threshold_m = s.kind == "bunny" ? 0.005 / s.metres_per_unit : 0.05;
          const auto m = higs::evaluate_mesh_observed(mesh, *s.gt_mesh, metrics, s.region);
          const double ch = m.chamfer_l1_m * s.metres_per_unit;
          cell.chamfer_m.push_back(ch);
          run["chamfer_l1_m"] = higs::finite_or_null(ch);
        }
        scene_json["runs"].push_back(run);
      }
    }
    std::printf("  %s %-16s done\n", s.name.c_str(), e.label().c_str());
    std::fflush(stdout);
  }
  out["scenes"].push_back(scene_json);
}

void print_table(const std::string& kind, const std::vector<ErrorLevel>& levels,
                 std::map<size_t, std::map<std::string, Cell>>& by_level, Json& out) {
  const bool mm = kind == "bunny";
  std::printf("\n%s: per moved submap, %s\n%-16s %-12s %8s %9s %9s %10s %10s %8s %9s\n", kind.c_str(),
              mm ? "translation in mm" : "translation in m", "initial error", "method", "time_s", "rot_mean",
              "rot_med", mm ? "tr_mean" : "tr_mean", mm ? "tr_med" : "tr_med", "success", "chamfer");
  Json table = Json::array();
  for (size_t li = 0; li < levels.size(); ++li) {
    for (const auto& method : kMethods) {
      Cell& c = by_level[li][method];
      const double scale = mm ? 1000.0 : 1.0;
      const double chamfer = mean_of(c.chamfer_m) * (mm ? 1000.0 : 100.0);
      std::printf("%-16s %-12s %8.3f %9.2f %9.2f %10.4f %10.4f %7.0f%% %8.2f%s\n", levels[li].label().c_str(),
                  method.c_str(), mean_of(c.time_s), mean_of(c.rot_deg), median_of(c.rot_deg),
                  scale * mean_of(c.trans_m), scale * median_of(c.trans_m),
                  c.total ? 100.0 * c.success / c.total : 0.0, chamfer, mm ? "mm" : "cm");
      table.push_back({{"error_deg", levels[li].deg}, {"error_m", levels[li].m}, {"method", method},
                       {"time_s_mean", mean_of(c.time_s)}, {"rot_deg_mean", mean_of(c.rot_deg)},
                       {"rot_deg_median", median_of(c.rot_deg)}, {"trans_m_mean", mean_of(c.trans_m)},
                       {"trans_m_median", median_of(c.trans_m)},
                       {"success_rate", c.total ? double(c.success) / c.total : 0.0}, {"submaps", c.total},
                       {"chamfer_l1_m_mean", higs::finite_or_null(mean_of(c.chamfer_m))}});
    }
  }
  out["tables"][kind] = table;
  std::fflush(stdout);
}

void write_box_plot(const std::string& path, const std::string& kind, const std::vector<ErrorLevel>& levels,
                    std::map<size_t, std::map<std::string, Cell>>& by_level) {
  const std::vector<cv::Scalar> colours{{40, 40, 220}, {0, 150, 255}, {0, 190, 120}, {200, 120, 0}, {150, 60, 150}};
  std::vector<higs::BoxSeries> rot, trans;
  for (size_t m = 0; m < kMethods.size(); ++m) {
    higs::BoxSeries r{kMethods[m], {}, colours[m]}, t{kMethods[m], {}, colours[m]};
    for (size_t li = 0; li < levels.size(); ++li) {
      r.groups.push_back(by_level[li][kMethods[m]].rot_deg);
      t.groups.push_back(by_level[li][kMethods[m]].trans_m);
    }
    rot.push_back(r);
    trans.push_back(t);
  }
  higs::BoxPlotConfig c;
  for (const auto& e : levels) c.group_labels.push_back(e.label());
  c.x_label = "initial error per submap";
  c.title = kind + ": rotation error after alignment (deg)";
  c.y_label = "deg";
  c.y_max = 2 * levels.back().deg;
  const cv::Mat a = higs::render_box_plot(rot, c);
  c.title = kind + ": translation error after alignment (m)";
  c.y_label = "m";
  c.y_max = 2 * levels.back().m;
  const cv::Mat b = higs::render_box_plot(trans, c);
  higs::write_box_plots_png(path, {a, b});
}

std::vector<ErrorLevel> parse_errors(const std::vector<std::string>& specs, double scale_m) {
  std::vector<ErrorLevel> out;
  for (const auto& s : specs) {
    const auto colon = s.find(':');
    if (colon == std::string::npos) throw higs::Error("--errors: expected DEG:M, got '" + s + "'");
    out.push_back({std::stod(s.substr(0, colon)), scale_m * std::stod(s.substr(colon + 1))});
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Submap alignment: Algorithm 2 vs prediction-only and ICP, and the Table 8 ablation"};
  app.name("bench_align");
  Options o;
  higs::bench::add_bench_options(app, o.bench);
  app.add_option("--seeds", o.seeds, "held-out synthetic room seeds")->capture_default_str();
  app.add_option("--frames", o.frames, "frames per synthetic room")->capture_default_str();
  app.add_option("--trials", o.trials, "random perturbations per initial error")->capture_default_str();
  app.add_option("--errors", o.errors, "initial errors DEG:M (rooms, 7-Scenes)")->capture_default_str();
  app.add_option("--bunny-errors", o.bunny_errors, "initial errors DEG:M of the bunny (its metres)")
      ->capture_default_str();
  app.add_option("--keep-maps", o.keep_maps,
                 "folder for each scene's map at its true poses and the first perturbed map per error level");
  app.add_option("--bunny-scale", o.bunny_scale,
                 "map the bunny scaled by this (0.5 m / 0.1 m voxels are 0.5 / scale m on the real bunny)")
      ->capture_default_str();
  app.add_option("--room-poses", o.room_poses,
                 "rooms' submaps mapped from the exact poses (gt) or by local SLAM on the drifting odometry (slam)")
      ->check(CLI::IsMember({"gt", "slam"}))
      ->capture_default_str();
  app.add_flag("!--no-rooms", o.rooms, "skip the synthetic rooms");
  app.add_option("--bunny", o.bunny, "stanford-bunny folder, 'auto' (HIGS_DATA_DIR) or 'none'")->capture_default_str();
  app.add_option("--kitchen", o.kitchen, "7-Scenes redkitchen folder, 'auto' or 'none'")->capture_default_str();
  app.add_option("--decoder", o.decoder, "SDF decoder weights (default: the shipped one)");
  app.add_option("--plots", o.plots, "folder for the box plots")->capture_default_str();
  app.add_option("--mesh-voxel", o.mesh_voxel_m, "marching-cubes spacing of the Chamfer meshes (m)")
      ->capture_default_str();
  std::string overrides;
  app.add_option("--methods", kMethods, "methods to run")->capture_default_str();
  app.add_option("--align-config", overrides, "JSON object of align keys for every neural method");
  app.add_option("--chamfer-trials", o.chamfer_trials, "trials per setting whose fused mesh is evaluated")
      ->capture_default_str();
  return higs::bench::run_bench(app, o.bench, argc, argv, [&] {
    if (!overrides.empty()) g_overrides = Json::parse(overrides);
    std::filesystem::create_directories(o.plots);
    if (!o.keep_maps.empty()) std::filesystem::create_directories(o.keep_maps);
    const std::vector<ErrorLevel> levels = parse_errors(o.errors, 1.0);
    // Bunny errors (default): the paper's rotations with object-scale translations.
    const std::vector<ErrorLevel> bunny_levels = parse_errors(o.bunny_errors, 1.0);
    std::map<std::string, std::map<size_t, std::map<std::string, Cell>>> cells;
    Json out = {{"scenes", Json::array()}, {"tables", Json::object()}, {"trials", o.trials},
                {"methods", kMethods}, {"seeds", o.seeds}, {"frames", o.frames}};
    out["configs"] = Json::object();
    for (const auto& m : kMethods) {
      if (m != "icp") out["configs"][m] = method_config(m, 0.0).to_json();
    }
    if (o.rooms) for (uint64_t seed : o.seeds) run_scene(synth_scene(seed, o), levels, o, cells, out);
    const std::string bunny = higs::bench::find_shared_data(o.bunny, "stanford-bunny");
    if (!bunny.empty()) run_scene(bunny_scene(bunny, o), bunny_levels, o, cells, out);
    const std::string kitchen = higs::bench::find_shared_data(o.kitchen, "7scenes-redkitchen");
    if (!kitchen.empty()) run_scene(kitchen_scene(kitchen, o), levels, o, cells, out);
    for (auto& [kind, by_level] : cells) {
      const auto& lv = kind == "bunny" ? bunny_levels : levels;
      print_table(kind, lv, by_level, out);
      write_box_plot(o.plots + "/align_" + (kind == "7-scenes" ? std::string("7scenes") : kind) + ".png", kind, lv,
                     by_level);
    }
    higs::bench::write_json(o.bench.json_file, out);
    return 0;
  });
}
