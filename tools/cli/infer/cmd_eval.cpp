// higs_infer eval: reconstruction metrics of a mesh against a ground-truth
// mesh (core/mesh_metrics.h), optionally restricted to observed space.

#include <cstdio>
#include <memory>

#include "cli/common/app.h"
#include "core/base/file_util.h"
#include "core/base/output_paths.h"
#include "core/mesh/mesh_ops.h"
#include "core/mesh/mesh_metrics.h"
#include "core/io/ply_io.h"

namespace higs::cli {
namespace {

struct EvalOptions {
  std::string mesh;
  std::string gt;
  std::string out;
  std::string observed;
  double threshold_m = 0.05;
};

void run_eval(const AppState& state, const EvalOptions& o, bool threshold_set) {
  const Json doc = resolve_config(state.opts, {"eval"});
  MeshMetricsConfig config = MeshMetricsConfig::from_json(doc.value("eval", Json::object()), "eval");
  if (threshold_set) config.threshold_m = o.threshold_m;  // flags win over the config file
  config.validate("eval");

  require_output_file("--out", o.out, {{"--mesh", o.mesh}, {"--gt", o.gt}, {"--observed", o.observed}});
  const TriangleMesh pred = read_ply(o.mesh);
  require_finite_vertices(pred, "--mesh '" + o.mesh + "'");
  const TriangleMesh gt = read_ply(o.gt);
  require_finite_vertices(gt, "--gt '" + o.gt + "'");
  ReconstructionMetrics m;
  if (o.observed.empty()) {
    m = evaluate_mesh(pred, gt, config);
  } else {
    const TriangleMesh observed = read_ply(o.observed);
    require_finite_vertices(observed, "--observed '" + o.observed + "'");
    m = evaluate_mesh_observed(pred, gt, config, observed.vertices);
  }
  Json out = m.to_json();
  out["fscore_threshold_m"] = config.threshold_m;
  out["mesh"] = o.mesh;
  out["gt"] = o.gt;
  out["observed"] = o.observed.empty() ? Json(nullptr) : Json(o.observed);
  write_file_atomic(o.out, out.dump(2) + "\n");
  write_effective_config(o.out, Json{{"eval", config.to_json()}});
  std::printf(
      "eval: chamfer-L1 %.2f cm, accuracy %.2f cm, completeness %.2f cm, F-score@%.0f cm "
      "%.1f %% (precision %.1f %%, recall %.1f %%)\n",
      100 * m.chamfer_l1_m, 100 * m.accuracy_m, 100 * m.completeness_m, 100 * config.threshold_m,
      100 * m.fscore, 100 * m.precision, 100 * m.recall);
}

}  // namespace

void add_eval_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Compare a mesh with a ground-truth mesh (Chamfer-L1, F-score) and write JSON");
  cmd->footer(
      "Both meshes are sampled by area (eval.num_samples points each; a PLY without faces is\n"
      "used as its points). accuracy_m = mean distance pred -> gt, completeness_m = gt -> pred,\n"
      "chamfer_l1_m = their mean; precision / recall / fscore (0..1) at fscore_threshold_m.\n"
      "--observed restricts completeness and recall to ground truth within\n"
      "eval.region_radius_m of the given points. Config section \"eval\": threshold_m,\n"
      "num_samples, seed, region_radius_m.");
  cmd->add_option("--mesh", o->mesh, "Predicted mesh (.ply)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--gt", o->gt, "Ground-truth mesh (.ply)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Metrics file (.json)")->required();
  cmd->add_option("--threshold", o->threshold_m, "F-score distance threshold in metres")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--observed", o->observed,
                  "Observed points (.ply, e.g. back-projected depth): only ground truth within "
                  "eval.region_radius_m of them counts for completeness and recall")
      ->check(CLI::ExistingFile);
  cmd->callback([&state, o, cmd] {
    const bool threshold_set = cmd->count("--threshold") > 0;
    state.action = [&state, o, threshold_set] { run_eval(state, *o, threshold_set); };
  });
}

}  // namespace higs::cli
