// higs_infer eval-traj: ATE and RPE of an estimated trajectory against a
// reference (core/geometry/trajectory_metrics.h; evo's definitions).
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

#include "cli/common/app.h"
#include "core/base/file_util.h"
#include "core/geometry/trajectory.h"
#include "core/geometry/trajectory_metrics.h"

namespace higs::cli {
namespace {

struct EvalTrajOptions {
  std::string est, ref, format = "tum", align = "se3", out;
  double max_diff_s = 0.01;
  double rpe_delta = 1.0;
  std::string rpe_unit = "frames";
};

Trajectory read_trajectory(const std::string& path, const std::string& format) {
  return format == "kitti" ? read_kitti_trajectory(path) : read_tum_trajectory(path);
}

void print_stats(const char* name, const ErrorStats& s, double scale, const char* unit) {
  std::printf("%-22s %10.4f %10.4f %10.4f %10.4f  %s\n", name, s.rmse * scale, s.mean * scale, s.median * scale,
              s.max * scale, unit);
}

void run_eval_traj(const AppState& state, const EvalTrajOptions& o) {
  resolve_config(state.opts, {});
  Trajectory ref = read_trajectory(o.ref, o.format);
  Trajectory est = read_trajectory(o.est, o.format);
  if (o.format == "tum") {
    std::tie(ref, est) = associate(ref, est, o.max_diff_s);
    if (ref.empty()) throw Error("eval-traj: no timestamps of '" + o.est + "' match '" + o.ref + "' within " +
                                 std::to_string(o.max_diff_s) + " s");
  } else if (ref.size() != est.size()) {
    throw Error("eval-traj: '" + o.ref + "' has " + std::to_string(ref.size()) + " poses, '" + o.est + "' has " +
                std::to_string(est.size()) + " (KITTI files pair pose k with pose k)");
  }
  const AlignMode align = parse_align_mode(o.align, "--align");
  const AteResult ate = compute_ate(ref.T_world_sensor, est.T_world_sensor, align);
  RpeConfig rc;
  rc.delta = o.rpe_delta;
  rc.delta_unit = o.rpe_unit;
  rc.validate("--rpe");
  const RpeResult rpe = compute_rpe(ref.T_world_sensor, est.T_world_sensor, rc);
  std::printf("%zu pose pairs, alignment %s, RPE delta %g %s\n", ref.size(), to_string(align).c_str(), rc.delta,
              rc.delta_unit.c_str());
  std::printf("%-22s %10s %10s %10s %10s\n", "metric", "rmse", "mean", "median", "max");
  print_stats("ATE translation", ate.translation_m, 1, "m");
  print_stats("ATE rotation", ate.rotation_deg, 1, "deg");
  print_stats("RPE translation", rpe.translation_m, 1, "m");
  print_stats("RPE rotation", rpe.rotation_deg, 1, "deg");
  std::fflush(stdout);
  if (!o.out.empty()) {
    const Json j = {{"estimate", o.est}, {"reference", o.ref},  {"format", o.format}, {"pairs", ref.size()},
                    {"align", o.align},  {"ate", ate.to_json()}, {"rpe", rpe.to_json()},
                    {"rpe_config", rc.to_json()}};
    write_file_atomic(o.out, j.dump(2) + "\n");
  }
}

}  // namespace

void add_eval_traj_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<EvalTrajOptions>();
  CLI::App* cmd = app.add_subcommand("eval-traj", "ATE / RPE of a trajectory against a reference (evo's definitions)");
  cmd->add_option("--est", o->est, "Estimated trajectory")->required()->check(CLI::ExistingFile);
  cmd->add_option("--ref", o->ref, "Reference trajectory")->required()->check(CLI::ExistingFile);
  cmd->add_option("--format", o->format, "tum (timestamps, associated) or kitti (pose k with pose k)")
      ->check(CLI::IsMember({"tum", "kitti"}))
      ->capture_default_str();
  cmd->add_option("--align", o->align, "Alignment of the estimate for ATE: se3, sim3 or none")
      ->check(CLI::IsMember({"se3", "sim3", "none"}))
      ->capture_default_str();
  cmd->add_option("--max-diff", o->max_diff_s, "TUM association: largest timestamp difference (s)")
      ->capture_default_str();
  cmd->add_option("--rpe-delta", o->rpe_delta, "RPE pair distance")->capture_default_str();
  cmd->add_option("--rpe-unit", o->rpe_unit, "RPE distance unit: frames or m")
      ->check(CLI::IsMember({"frames", "m"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Also write the results as JSON here");
  cmd->callback([&state, o] { state.action = [&state, o] { run_eval_traj(state, *o); }; });
}

}  // namespace higs::cli
