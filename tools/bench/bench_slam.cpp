// Local SLAM benchmark (the paper's Table 3 on our data): for each odometry
// source (icp, and the synthetic world's drifting odometry "dataset") the
// rows "odometry + mapping" (poses kept, keyframes mapped) and "odometry +
// SLAM" (every frame tracked), plus SLAM with joint_window (poses of the
// mapping window optimised with the features), on held-out synthetic rooms
// (100 noisy 320x240 frames) and on 7-Scenes redkitchen (ICP only; Chamfer
// against the 1 cm TSDF of the same frames at the given poses). Columns:
// ATE translation RMSE (cm) and rotation RMSE (deg), both SE(3)-aligned,
// Chamfer-L1 (cm), F-score, tracking ms per frame, mapping ms per keyframe,
// frames per second (processing time: odometry + tracking + mapping, not
// the rendering or loading of frames). Then localisation on a saved map of
// room 0 (the `map` pipeline with ground-truth poses) from a start 5 cm / 3
// deg off, on frames rendered with other depth noise, motion guesses from ICP. Table, JSON and one
// trajectory plot per run.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "bench_util.h"
#include "cli/common/trajectory_outputs.h"
#include "cli/common/weights.h"
#include "core/data/open_dataset.h"
#include "core/data/synth_dataset.h"
#include "core/mesh/mesh_metrics.h"
#include "core/synth/odometry.h"
#include "models/encoders/sdf_encoder.h"
#include "slam/baselines/tsdf_fusion.h"
#include "slam/mapping/sdf_map_run.h"
#include "slam/sdf/ray_bank.h"
#include "slam/system/slam_run.h"

namespace {

struct Options {
  higs::bench::BenchOptions bench;
  std::vector<uint64_t> seeds{0, 1, 2, 3, 4};
  int64_t frames = 100;
  std::string kitchen = "auto";
  std::string decoder;
  std::string plots = "bench_slam_plots";
  double mesh_voxel_m = 0.02;
  bool joint = true;
  bool localize = true;
};

struct Row {
  std::string scene, odometry, mode;
  higs::Json m;  // run_slam metrics (+ chamfer for real data)
};


double rmse(const higs::Json& m, const char* key, const char* part) {
  return m.contains(key) ? m[key][part]["rmse"].get<double>() : NAN;
}
double num(const higs::Json& m, const char* key) {
  return m.contains(key) && m[key].is_number() ? m[key].get<double>() : NAN;
}

void print_row(const Row& r) {
  std::printf("%-20s %-8s %-12s %8.2f %8.2f %8.2f %8.2f %7.1f %8.1f %9.1f %6.2f %4d\n", r.scene.c_str(),
              r.odometry.c_str(), r.mode.c_str(), 100 * rmse(r.m, "odometry_ate", "translation_m"),
              100 * rmse(r.m, "ate", "translation_m"), rmse(r.m, "ate", "rotation_deg"),
              100 * num(r.m, "chamfer_l1_m"), 100 * num(r.m, "fscore"), num(r.m, "tracking_ms_per_frame"),
              num(r.m, "mapping_ms_per_keyframe"), num(r.m, "fps"), r.m["submaps"].get<int>());
  std::fflush(stdout);
}

Row run_one(const higs::Dataset& ds, const std::string& scene, const std::string& odometry, const std::string& mode,
            const Options& o, const higs::TriangleMesh* reference) {
  higs::SlamRunConfig c;
  c.mesh_voxel_m = o.mesh_voxel_m;
  c.slam.track_frames = mode != "mapping";
  c.slam.mapping.joint_window = mode == "slam-joint";
  const std::string dec = o.decoder.empty() ? higs::cli::default_weights_path("sdf_decoder.pt") : o.decoder;
  higs::SlamRunResult r = higs::run_slam(ds, higs::load_sdf_decoder(dec), c, odometry);
  Row row{scene, odometry, mode, r.metrics};
  if (reference) {
    // Real data: the 1 cm TSDF at the given poses, in the region the frames saw.
    higs::RayBank bank(0.07, 12.0);
    for (int64_t i = 0; i < ds.size(); ++i) bank.add_frame(ds.frame(i));
    const auto e = higs::evaluate_mesh_observed(r.mesh, *reference, c.metrics, bank.surface_points(300000, 1));
    row.m["chamfer_l1_m"] = higs::finite_or_null(e.chamfer_l1_m);
    row.m["fscore"] = e.fscore;
  }
  const std::string dir = o.plots + "/" + scene + "_" + odometry + "_" + mode;
  std::filesystem::create_directories(dir);
  higs::cli::write_trajectory_outputs(dir, r.estimate, r.odometry, r.reference, &r.map,
                                      scene + ": " + odometry + " + " + mode);
  row.m.erase("submap_grids");
  return row;
}

// Means over the synthetic rooms per (odometry, mode).
higs::Json summarise(const std::vector<Row>& rows) {
  std::map<std::string, std::vector<const Row*>> groups;
  for (const auto& r : rows) {
    if (r.scene.rfind("synth:", 0) == 0) groups[r.odometry + " + " + r.mode].push_back(&r);
  }
  higs::Json s = higs::Json::object();
  std::printf("\nmean over synthetic rooms\n%-24s %5s %9s %8s %8s %8s %7s %6s\n", "run", "rooms", "odoATEcm",
              "ATEcm", "ATEdeg", "chamfer", "F%", "fps");
  for (const auto& [name, list] : groups) {
    double a = 0, b = 0, rd = 0, ch = 0, f = 0, fps = 0;
    for (const Row* r : list) {
      a += rmse(r->m, "odometry_ate", "translation_m"), b += rmse(r->m, "ate", "translation_m");
      rd += rmse(r->m, "ate", "rotation_deg"), ch += num(r->m, "chamfer_l1_m"), f += num(r->m, "fscore");
      fps += num(r->m, "fps");
    }
    const double n = double(list.size());
    std::printf("%-24s %5zu %9.2f %8.2f %8.2f %8.2f %7.1f %6.2f\n", name.c_str(), list.size(), 100 * a / n,
                100 * b / n, rd / n, 100 * ch / n, 100 * f / n, fps / n);
    s[name] = {{"rooms", list.size()}, {"odometry_ate_m", a / n}, {"ate_m", b / n}, {"ate_deg", rd / n},
               {"chamfer_l1_m", ch / n}, {"fscore", f / n}, {"fps", fps / n}};
  }
  return s;
}

higs::Json localisation(const Options& o) {
  // The map: room seeds[0] mapped with its ground-truth poses (`map` pipeline).
  higs::SynthDatasetConfig sc;
  sc.seed = o.seeds.at(0);
  sc.frames = o.frames;
  sc.features = false;
  sc.utterances = false;
  const higs::SynthDataset mapped(sc);
  const std::string dec = o.decoder.empty() ? higs::cli::default_weights_path("sdf_decoder.pt") : o.decoder;
  higs::SdfMapRunConfig mc;
  const auto encoders = higs::load_sdf_encoders(higs::cli::sdf_encoder_dir_or_shipped("", 2), 2);
  const higs::SdfMapRunResult map = higs::run_sdf_mapping(mapped, higs::load_sdf_decoder(dec), mc, encoders);
  // New frames of the same walk with other depth noise; the start 5 cm / 3 deg off.
  sc.render.noise_seed = 77;
  const higs::SynthDataset frames(sc);
  Eigen::Matrix<double, 6, 1> xi;
  const double rot = 3.0 * M_PI / 180.0;
  xi << rot / std::sqrt(3.0), rot / std::sqrt(3.0), -rot / std::sqrt(3.0), 0.03, 0.04, 0.0;
  const Eigen::Matrix4d start = frames.ground_truth()->T_world_sensor[0] * higs::synth::se3_exp(xi);
  higs::LocalizeConfig lc;
  // ICP motion guesses: the synthetic walk moves ~17 cm and ~5 deg per frame,
  // far more than constant velocity predicts from a standing start.
  const higs::LocalizeResult r = higs::run_localization(frames, map.map, lc, "icp", start);
  std::printf("\nlocalisation on the saved map of synth:%llu (%lld frames, start 5 cm / 3 deg off)\n",
              static_cast<unsigned long long>(sc.seed), static_cast<long long>(o.frames));
  std::printf("  ATE in the map frame: %.2f cm RMSE (max %.2f cm), rotation %.2f deg RMSE; %.1f fps\n",
              100 * r.metrics["ate_unaligned"]["translation_m"]["rmse"].get<double>(),
              100 * r.metrics["ate_unaligned"]["translation_m"]["max"].get<double>(),
              r.metrics["ate_unaligned"]["rotation_deg"]["rmse"].get<double>(), r.metrics["fps"].get<double>());
  std::printf("  target ATE < 2 cm: %s\n",
              r.metrics["ate_unaligned"]["translation_m"]["rmse"].get<double>() < 0.02 ? "met" : "MISSED");
  std::filesystem::create_directories(o.plots + "/localize");
  higs::cli::write_trajectory_outputs(o.plots + "/localize", r.estimate, {}, r.reference, &map.map,
                                      "localize on synth:" + std::to_string(sc.seed));
  return r.metrics;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Local SLAM: odometry + mapping vs odometry + SLAM (Table 3), and localisation"};
  app.name("bench_slam");
  Options o;
  higs::bench::add_bench_options(app, o.bench);
  app.add_option("--seeds", o.seeds, "held-out synthetic room seeds")->capture_default_str();
  app.add_option("--frames", o.frames, "frames per synthetic room")->capture_default_str();
  app.add_option("--kitchen", o.kitchen, "7-Scenes redkitchen folder, 'auto' (HIGS_DATA_DIR) or 'none'")
      ->capture_default_str();
  app.add_option("--decoder", o.decoder, "SDF decoder weights (default: the shipped one)");
  app.add_option("--plots", o.plots, "folder for the trajectory plots")->capture_default_str();
  app.add_option("--mesh-voxel", o.mesh_voxel_m, "marching-cubes spacing (m)")->capture_default_str();
  app.add_flag("!--no-joint", o.joint, "skip the joint_window rows");
  app.add_flag("!--no-localize", o.localize, "skip the localisation run");
  return higs::bench::run_bench(app, o.bench, argc, argv, [&] {
    std::vector<Row> rows;
    std::printf("%-20s %-8s %-12s %8s %8s %8s %8s %7s %8s %9s %6s %4s\n", "scene", "odometry", "mode", "odoATEcm",
                "ATEcm", "ATEdeg", "chamfer", "F%", "track_ms", "map_ms/kf", "fps", "subm");
    for (uint64_t seed : o.seeds) {
      higs::SynthDatasetConfig sc;
      sc.seed = seed;
      sc.frames = o.frames;
      sc.features = false;
      sc.utterances = false;
      const higs::SynthDataset ds(sc);
      const std::string scene = "synth:" + std::to_string(seed);
      for (const char* odo : {"icp", "dataset"}) {
        for (const char* mode : {"mapping", "slam", "slam-joint"}) {
          if (std::string(mode) == "slam-joint" && (!o.joint || std::string(odo) != "icp")) continue;
          rows.push_back(run_one(ds, scene, odo, mode, o, nullptr));
          print_row(rows.back());
        }
      }
    }
    const std::string kitchen = higs::bench::find_shared_data(o.kitchen, "7scenes-redkitchen");
    if (!kitchen.empty()) {
      const auto ds = higs::open_dataset("7scenes:" + kitchen);
      std::vector<higs::Frame> frames;
      for (int64_t i = 0; i < ds->size(); ++i) frames.push_back(ds->frame(i));
      higs::TsdfFusionConfig tc;
      tc.voxel_size_m = 0.01;
      const higs::TriangleMesh reference = higs::fuse_frames(frames, tc).extract_mesh();
      for (const char* mode : {"mapping", "slam"}) {
        rows.push_back(run_one(*ds, "7scenes-redkitchen", "icp", mode, o, &reference));
        print_row(rows.back());
      }
    }
    higs::Json out = {{"rows", higs::Json::array()}, {"frames", o.frames}, {"seeds", o.seeds}};
    for (const auto& r : rows) out["rows"].push_back({{"scene", r.scene}, {"odometry", r.odometry}, {"mode", r.mode}, {"metrics", r.m}});
    out["means"] = summarise(rows);
    if (o.localize) out["localisation"] = localisation(o);
    higs::bench::write_json(o.bench.json_file, out);
    return 0;
  });
}
