// higs_infer query: SDF values and spatial gradients of an SDF map at given
// points.
#include <spdlog/spdlog.h>

#include <limits>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sdf_map_input.h"
#include "core/io/point_table_io.h"
#include "core/base/progress.h"

namespace higs::cli {
namespace {

struct QueryOptions {
  SdfMapInput input;
  std::string points;
  std::string out;
  int64_t batch = 1 << 16;
  bool no_gradient = false;
};

void run_query(const AppState& state, const QueryOptions& o) {
  resolve_config(state.opts, {});  // no settings of its own; rejects stray --set sections
  require_output_file("--out", o.out, {{"--points", o.points}, {"--map", o.input.map},
                                      {"--decoder", o.input.decoder}});
  SdfMap map = o.input.load();
  // The world field (Submap Fusion over every submap; one submap = its field).
  FusedSdfField field = map.fused();
  // Only the point gradient is wanted: constant features and weights keep
  // autograd from computing theirs.
  for (auto& p : field->parameters()) p.requires_grad_(false);
  const torch::Tensor pts = read_points_file(o.points);
  const int64_t n = pts.size(0);
  spdlog::info("query: {} points from '{}'", n, o.points);

  std::vector<torch::Tensor> rows;
  Progress progress("query", n);
  for (int64_t i = 0; i < n; i += o.batch) {
    const torch::Tensor p = pts.slice(0, i, std::min(n, i + o.batch));
    torch::Tensor sdf, grad;
    if (o.no_gradient) {
      sdf = field->sdf_no_grad(p);
    } else {
      std::tie(sdf, grad) = field->sdf_and_gradient(p);
    }
    torch::NoGradGuard no_grad;
    // Outside every submap's box (or at a NaN / inf point) the map knows
    // nothing: SDF NaN and gradient 0 instead of the decoder's answer to zero
    // features, as the exported TorchScript map does.
    const torch::Tensor known = field->inside_any(p);
    sdf = torch::where(known, sdf, torch::full_like(sdf, std::numeric_limits<float>::quiet_NaN()));
    if (grad.defined()) grad = torch::where(known.unsqueeze(1), grad, torch::zeros_like(grad));
    const torch::Tensor observed = observed_mask(map, p).to(torch::kFloat32).unsqueeze(1);
    rows.push_back(o.no_gradient ? torch::cat({p, sdf.unsqueeze(1), observed}, 1)
                                 : torch::cat({p, sdf.unsqueeze(1), grad, observed}, 1));
    progress.advance(p.size(0));
  }
  progress.finish();
  const std::vector<std::string> columns =
      o.no_gradient ? std::vector<std::string>{"x", "y", "z", "sdf", "observed"}
                    : std::vector<std::string>{"x", "y", "z", "sdf", "gx", "gy", "gz", "observed"};
  const torch::Tensor table =
      rows.empty() ? torch::zeros({0, int64_t(columns.size())}) : torch::cat(rows);
  write_table_file(o.out, table, columns);
  write_effective_config(o.out, Json{{"query", {{"points", o.points},
                                                {"batch", o.batch},
                                                {"no_gradient", o.no_gradient},
                                                {"columns", columns}}},
                                     {"input", o.input.to_json()}});
  const int64_t unobserved = n - table.select(1, table.size(1) - 1).sum().item<int64_t>();
  spdlog::info("query: wrote {} rows to '{}' ({} outside observed space)", n, o.out, unobserved);
}

}  // namespace

void add_query_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<QueryOptions>();
  CLI::App* cmd = app.add_subcommand(
      "query", "Evaluate an SDF map at points: signed distance and spatial gradient");
  cmd->footer(
      "SDF in metres, > 0 in free space; gradient by autograd through the grid query.\n"
      "Input (--points, by extension): .ply = the vertices of a point cloud or mesh;\n"
      "  .npy = float32/float64 array [N,3]; anything else = text, one 'x y z' per line\n"
      "  (spaces, tabs or commas; '#' comments and a non-numeric header line skipped,\n"
      "  further columns such as intensity ignored).\n"
      "Output (--out, by extension), one row per point in input order, columns\n"
      "  x y z sdf gx gy gz observed (without --no-gradient) or x y z sdf observed:\n"
      "  .npy = float32 array [N,8] or [N,5]; .csv = comma-separated with a header row;\n"
      "  anything else = space-separated text with a '# x y z ...' first line.\n"
      "  observed = 1 inside the map's observed space, else 0 (values there are not\n"
      "  backed by data). Outside every grid box, and at NaN / inf points, sdf = nan\n"
      "  and the gradient is 0: the map knows nothing there.");
  o->input.add_options(cmd, true);
  cmd->add_option("--points", o->points, "Points file (.ply, .npy or text)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output table (.csv, .npy or text)")->required();
  cmd->add_option("--batch", o->batch, "Points per batch")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_flag("--no-gradient", o->no_gradient, "SDF only (no autograd, faster)");
  cmd->callback([&state, o] { state.action = [&state, o] { run_query(state, *o); }; });
}

}  // namespace higs::cli
