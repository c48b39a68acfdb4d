// higs_infer slam: posed-or-not depth frames -> local SLAM (tracking,
// keyframe mapping, submaps; slam/system/local_slam.h) -> map.higs (all
// submaps), mesh.ply (fused), sdf_slice.png, trajectory files, metrics.json.
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/dataset_input.h"
#include "cli/common/trajectory_outputs.h"
#include "cli/common/weights.h"
#include "core/base/file_util.h"
#include "core/data/open_dataset.h"
#include "core/io/ply_io.h"
#include "core/viz/sdf_slice.h"
#include "models/fields/sdf_map_io.h"
#include "slam/system/slam_run.h"

namespace higs::cli {
namespace {

struct SlamOptions {
  std::string dataset, out, decoder;
  std::string odometry = "icp";
  bool no_tracking = false;
  bool align = false;
  double slice_z_m = std::numeric_limits<double>::quiet_NaN();
};

// sdf_slice.png of the fused world field at one height (default: 40 % up the
// box around all submaps), unobserved space grey.
void write_fused_slice(const std::string& path, const SdfMap& map, double z_m) {
  FusedSdfField field = map.fused();
  const auto [lo, hi] = field->world_bounds();
  if (!std::isfinite(z_m)) z_m = lo.z() + 0.4 * (hi.z() - lo.z());
  write_sdf_slice_png(
      path, [&field](const torch::Tensor& p) { return field->sdf_no_grad(p); }, lo, hi, z_m, 0.02,
      [&map](const torch::Tensor& p) { return observed_mask(map, p); });
}

std::string cm_or_na(const Json& m, const char* a, const char* b, double scale) {
  if (!m.contains(a) || !m[a].contains(b)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", m[a][b]["rmse"].get<double>() * scale);
  return buf;
}

void run_slam_command(const AppState& state, const SlamOptions& o) {
  const Json doc = resolve_config(state.opts, {"slam", "synth", "align"});
  SlamRunConfig config = SlamRunConfig::from_json(doc.value("slam", Json::object()), "slam");
  if (o.no_tracking) config.slam.track_frames = false;  // flags win over the config
  config.validate("slam");
  // Outputs appear together at the end; an unwritable --out fails now.
  StagedFolder staged("--out", o.out, {{"--dataset", dataset_path_of(o.dataset)}, {"--decoder", o.decoder}});
  const std::string decoder_path = o.decoder.empty() ? default_weights_path("sdf_decoder.pt") : o.decoder;
  SdfDecoder decoder = load_sdf_decoder(decoder_path);
  Json synth_config;
  auto ds = open_cli_dataset(o.dataset, doc, synth_config);
  spdlog::info("slam: dataset '{}' ({} frames), odometry '{}', tracking {}", o.dataset, ds->size(), o.odometry,
               config.slam.track_frames ? "on" : "off");
  std::optional<SubmapAlignmentConfig> align;
  if (o.align) align = SubmapAlignmentConfig::from_json(doc.value("align", Json::object()), "align");
  SlamRunResult r = run_slam(*ds, decoder, config, o.odometry, align ? &*align : nullptr);

  r.map.info["dataset_spec"] = o.dataset;
  r.map.info["decoder_file"] = decoder_path;
  save_sdf_map(staged.staged("map.higs"), r.map);
  write_ply(staged.staged("mesh.ply"), r.mesh);
  write_fused_slice(staged.staged("sdf_slice.png"), r.map, o.slice_z_m);
  write_trajectory_outputs(staged.path(), r.estimate, r.odometry, r.reference, &r.map,
                           "slam: " + o.dataset + " (" + o.odometry + (config.slam.track_frames ? " + SLAM)" : " + mapping)"));
  Json& m = r.metrics;
  m["dataset"] = o.dataset;
  m["decoder"] = decoder_path;
  Json effective = {{"slam", config.to_json()}, {"odometry", o.odometry}};
  if (align) effective["align"] = align->to_json();
  if (!synth_config.is_null()) effective["synth"] = synth_config;
  m["config"] = effective;
  write_file_atomic(staged.staged("metrics.json"), m.dump(2) + "\n");
  write_effective_config(staged.path(), effective);
  staged.commit();
  std::printf("%-28s %s\n", "frames / keyframes / submaps",
              (std::to_string(m["frames"].get<int64_t>()) + " / " + std::to_string(m["keyframes"].get<int64_t>()) +
               " / " + std::to_string(m["submaps"].get<int64_t>()))
                  .c_str());
  std::printf("%-28s %.2f\n", "fps (processing)", m["fps"].get<double>());
  if (r.alignment) {
    std::printf("%-28s %.2f s, %zu pairs\n", "submap alignment", r.alignment->time_s, r.alignment->pairs.size());
  }
  std::printf("%-28s %s\n", "ATE estimate (cm)", cm_or_na(m, "ate", "translation_m", 100).c_str());
  std::printf("%-28s %s\n", "ATE odometry (cm)", cm_or_na(m, "odometry_ate", "translation_m", 100).c_str());
  if (m.contains("chamfer_l1_m") && !m["chamfer_l1_m"].is_null()) {
    std::printf("%-28s %.2f\n", "Chamfer-L1 (cm)", 100 * m["chamfer_l1_m"].get<double>());
    std::printf("%-28s %.1f\n", "F-score@5cm (%)", 100 * m["fscore"].get<double>());
  }
  std::fflush(stdout);
  spdlog::info("slam: wrote '{}'", o.out);
}

}  // namespace

void add_slam_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<SlamOptions>();
  CLI::App* cmd = app.add_subcommand(
      "slam", "Local SLAM: track every frame, map keyframes into submaps; write map, mesh, trajectory, metrics");
  cmd->add_option("--dataset", o->dataset, "Dataset spec (forms below)")->required();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--odometry", o->odometry, "Pose guesses: " + odometry_source_names())
      ->check(CLI::IsMember({"gt", "dataset", "icp", "constant-velocity"}))
      ->capture_default_str();
  cmd->add_flag("--no-tracking", o->no_tracking, "Keep the odometry poses and only map (odometry + mapping)");
  cmd->add_flag("--align", o->align,
                "Align the submaps at the end (Algorithm 2, config section \"align\") before meshing and evaluation");
  cmd->add_option("--decoder", o->decoder, "SDF decoder weights (default: weights/sdf_decoder.pt)");
  cmd->add_option("--slice-z", o->slice_z_m, "Height of sdf_slice.png in metres (default: 40 % up the map)");
  cmd->footer("Dataset specs (--dataset):\n" + dataset_spec_help() +
              "\nConfig section \"slam\" (configs/slam.json): tracking, mapping, submaps, keyframes, odometry.\n"
              "Outputs: map.higs, mesh.ply, sdf_slice.png, trajectory.txt (TUM), trajectory_kitti.txt,\n"
              "odometry.txt, trajectory.png, metrics.json, config.json.");
  cmd->callback([&state, o] { state.action = [&state, o] { run_slam_command(state, *o); }; });
}

}  // namespace higs::cli
