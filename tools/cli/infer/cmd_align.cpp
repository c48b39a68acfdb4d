// higs_infer align: a map of several submaps -> the same map with aligned
// submap poses (Algorithm 2, slam/alignment/submap_alignment.h), a table of
// the per-submap corrections and of the cost per stage on stdout, and a
// report (costs per iteration, time per stage) as JSON.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sdf_map_input.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "slam/alignment/submap_alignment.h"

namespace higs::cli {
namespace {

struct AlignOptions {
  SdfMapInput input;
  std::string out, report;
  std::vector<int> levels;      // empty = config
  std::string final_stage;      // empty = config
  std::vector<int> iterations;  // empty = config
  double radius_m = -1;         // < 0 = config
};

// Flags win over the config file's "align" section.
SubmapAlignmentConfig align_config(const AppState& state, const AlignOptions& o) {
  const Json doc = resolve_config(state.opts, {"align"});
  SubmapAlignmentConfig c = SubmapAlignmentConfig::from_json(doc.value("align", Json::object()), "align");
  if (!o.levels.empty()) {
    // Each level keeps its configured steps where it has them, else the last ones.
    const SubmapAlignmentConfig base = c;
    c.levels = o.levels;
    c.level_iterations.clear();
    c.level_learning_rates.clear();
    for (size_t i = 0; i < o.levels.size(); ++i) {
      const size_t k = std::min(i, base.levels.empty() ? 0 : base.levels.size() - 1);
      c.level_iterations.push_back(base.levels.empty() ? 45 : base.level_iterations[k]);
      c.level_learning_rates.push_back(base.levels.empty() ? 1e-2 : base.level_learning_rates[k]);
    }
  }
  if (!o.final_stage.empty()) c.final_stage = o.final_stage;
  if (!o.iterations.empty()) {
    const size_t want = c.levels.size() + (c.final_stage == "sdf" ? 1 : 0);
    if (o.iterations.size() != want) {
      throw Error("--iterations: expected " + std::to_string(want) + " counts (one per level" +
                  (c.final_stage == "sdf" ? std::string(", then the SDF stage)") : std::string(")")) + ", got " +
                  std::to_string(o.iterations.size()));
    }
    for (size_t i = 0; i < c.levels.size(); ++i) c.level_iterations[i] = o.iterations[i];
    if (c.final_stage == "sdf") c.final_iterations = o.iterations.back();
  }
  if (o.radius_m >= 0) c.trust_region.radius_m = o.radius_m;
  c.validate("align");
  return c;
}

void print_result(const SubmapAlignmentResult& r) {
  std::printf("%-8s %14s %14s\n", "submap", "correction_deg", "correction_m");
  for (size_t i = 0; i < r.aligned.size(); ++i) {
    const PoseChange d = pose_change(r.initial[i], r.aligned[i]);
    std::printf("%-8zu %14.3f %14.4f\n", i, d.rotation_deg, d.translation_m);
  }
  std::printf("\n%-12s %6s %6s %9s %13s %13s %9s\n", "stage", "iters", "pairs", "points", "cost_start",
              "cost_end", "time_s");
  for (const auto& s : r.stages) {
    std::printf("%-12s %6d %6d %9lld %13.6g %13.6g %9.3f\n", s.name.c_str(), s.iterations, s.pairs,
                static_cast<long long>(s.points), s.cost.front(), s.cost.back(), s.time_s);
  }
  std::printf("%-12s %6s %6s %9s %13s %13s %9.3f\n", "total", "", "", "", "", "", r.time_s);
  std::fflush(stdout);
}

void run_align(const AppState& state, const AlignOptions& o) {
  const SubmapAlignmentConfig config = align_config(state, o);
  namespace fs = std::filesystem;
  require_output_file("--out", o.out, {{"--map", o.input.map}, {"--decoder", o.input.decoder}});
  if (!o.report.empty()) {
    require_output_file("--report", o.report, {{"--map", o.input.map}, {"--out", o.out}});
  }
  const SdfMap map = o.input.load();
  const SubmapAlignmentResult r = align_submaps(map, config);
  if (map.num_submaps() < 2) {
    spdlog::warn("align: '{}' has {} submap; nothing to align, the map is written unchanged", o.input.map,
                 map.num_submaps());
  }
  SdfMap aligned = with_submap_poses(map, r.aligned);
  aligned.info["alignment"] = {{"config", config.to_json()}, {"time_s", r.time_s}, {"input", o.input.map}};
  save_sdf_map(o.out, aligned);
  const std::string report =
      o.report.empty() ? (fs::path(o.out).parent_path() / "align.json").string() : o.report;
  Json j = r.to_json();
  j["config"] = config.to_json();
  j["input"] = o.input.to_json();
  j["output"] = o.out;
  write_file_atomic(report, j.dump(2) + "\n");
  write_effective_config(o.out, Json{{"align", config.to_json()}, {"input", o.input.to_json()}});
  print_result(r);
  spdlog::info("align: {} submaps, {} overlapping pairs, {:.2f} s -> '{}', report '{}'", map.num_submaps(),
               r.pairs.size(), r.time_s, o.out, report);
}

}  // namespace

void add_align_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<AlignOptions>();
  CLI::App* cmd = app.add_subcommand(
      "align", "Align the submaps of a map by their grid features, coarse level first (Algorithm 2)");
  o->input.add_options(cmd, true);
  cmd->add_option("--out", o->out, "Aligned map (.higs); the input is left untouched")->required();
  cmd->add_option("--report", o->report, "Report JSON (default: align.json beside --out)");
  cmd->add_option("--levels", o->levels, "Feature levels to align by, 1 = coarse (e.g. 1,2)")->delimiter(',');
  cmd->add_option("--final", o->final_stage, "Final stage on the decoded SDF")
      ->check(CLI::IsMember({"sdf", "none"}));
  cmd->add_option("--iterations", o->iterations, "Adam steps per level, then of the SDF stage (e.g. 45,45,10)")
      ->delimiter(',');
  cmd->add_option("--radius", o->radius_m, "Trust-region radius in m (||(1 m * omega, v)||; ~ the expected error)")
      ->check(kNonNegative);
  cmd->footer(
      "Submap 0 stays fixed. Config section \"align\" (configs/align.json): levels, level_iterations,\n"
      "level_learning_rates, final_stage, final_iterations, final_learning_rate, final_lr_factor,\n"
      "feature_distance, trust_region, overlap_margin_m, sdf_band_m, max_points_per_pair, seed; flags win.\n"
      "`higs_infer mesh --map OUT` meshes the fused, aligned map.");
  cmd->callback([&state, o] { state.action = [&state, o] { run_align(state, *o); }; });
}

}  // namespace higs::cli
