// higs_infer localize: track new frames against a saved map with frozen
// features (no mapping); write the trajectory and its metrics.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/dataset_input.h"
#include "cli/common/sdf_map_input.h"
#include "cli/common/trajectory_outputs.h"
#include "core/base/file_util.h"
#include "core/data/open_dataset.h"
#include "slam/system/slam_run.h"

namespace higs::cli {
namespace {

struct LocalizeOptions {
  SdfMapInput input;
  std::string dataset, out, initial_pose;
  std::string odometry = "constant-velocity";
};

void run_localize(const AppState& state, const LocalizeOptions& o) {
  const Json doc = resolve_config(state.opts, {"localize", "synth"});
  const LocalizeConfig config = LocalizeConfig::from_json(doc.value("localize", Json::object()), "localize");
  std::optional<Eigen::Matrix4d> initial;
  if (!o.initial_pose.empty()) initial = parse_pose_text(o.initial_pose, "--initial-pose");
  StagedFolder staged("--out", o.out, {{"--dataset", dataset_path_of(o.dataset)}, {"--map", o.input.map},
                                       {"--decoder", o.input.decoder}, {"--initial-pose", o.initial_pose}});
  const SdfMap map = o.input.load();
  Json synth_config;
  auto ds = open_cli_dataset(o.dataset, doc, synth_config);
  spdlog::info("localize: {} frames of '{}' against '{}' ({} submap(s))", ds->size(), o.dataset, o.input.map,
               map.num_submaps());
  LocalizeResult r = run_localization(*ds, map, config, o.odometry, initial);
  write_trajectory_outputs(staged.path(), r.estimate, Trajectory{}, r.reference, &map, "localize: " + o.dataset);
  Json& m = r.metrics;
  m["dataset"] = o.dataset;
  m["map"] = o.input.map;
  Json effective = {{"localize", config.to_json()}, {"odometry", o.odometry}, {"input", o.input.to_json()},
                    {"initial_pose", o.initial_pose}};
  if (!synth_config.is_null()) effective["synth"] = synth_config;
  m["config"] = effective;
  write_file_atomic(staged.staged("metrics.json"), m.dump(2) + "\n");
  write_effective_config(staged.path(), effective);
  staged.commit();
  if (m.contains("ate")) {
    std::printf("%-28s %.2f\n", "ATE (cm, se3-aligned)", 100 * m["ate"]["translation_m"]["rmse"].get<double>());
    std::printf("%-28s %.2f\n", "ATE (cm, map frame)",
                100 * m["ate_unaligned"]["translation_m"]["rmse"].get<double>());
  }
  std::printf("%-28s %.2f\n", "fps (processing)", m["fps"].get<double>());
  std::fflush(stdout);
}

}  // namespace

void add_localize_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<LocalizeOptions>();
  CLI::App* cmd = app.add_subcommand("localize", "Track frames against a saved map (frozen features, no mapping)");
  o->input.add_options(cmd, true);
  cmd->add_option("--dataset", o->dataset, "Dataset spec (forms below)")->required();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--initial-pose", o->initial_pose,
                  "Pose of the first frame \"tx ty tz qx qy qz qw\" (default: the dataset's pose of frame 0)");
  cmd->add_option("--odometry", o->odometry, "Motion guesses: " + odometry_source_names())
      ->check(CLI::IsMember({"gt", "dataset", "icp", "constant-velocity"}))
      ->capture_default_str();
  cmd->footer("Dataset specs (--dataset):\n" + dataset_spec_help() +
              "\nConfig section \"localize\": tracking, odometry, max_frames, frame_stride, seed, rpe.\n"
              "Outputs: trajectory.txt (TUM), trajectory_kitti.txt, trajectory.png, metrics.json, config.json.");
  cmd->callback([&state, o] { state.action = [&state, o] { run_localize(state, *o); }; });
}

}  // namespace higs::cli
