// higs_infer export: write an SDF map or a bare SDF decoder as a TorchScript
// module (models/torchscript_export.h) that torch.jit.load reads in Python
// or C++ without HIGS.
#include <spdlog/spdlog.h>

#include <memory>

#include "cli/common/app.h"
#include "cli/common/sdf_map_input.h"
#include "core/base/error.h"
#include "models/export/torchscript_export.h"

namespace higs::cli {
namespace {

struct ExportOptions {
  SdfMapInput input;
  std::string out;
};

void run_export(const AppState& state, const ExportOptions& o) {
  resolve_config(state.opts, {});  // no settings of its own; rejects stray --set sections
  Json record;
  if (!o.input.map.empty()) {
    const SdfMap map = o.input.load();
    export_sdf_map(map, o.out);
    record = {{"export", {{"kind", "map"}, {"out", o.out}}}, {"input", o.input.to_json()}};
    spdlog::info("export: map '{}' -> '{}' (forward(points[N,3]) -> sdf[N], features(points))",
                 o.input.map, o.out);
  } else if (!o.input.decoder.empty()) {
    SdfDecoder decoder = load_sdf_decoder(o.input.decoder);
    export_sdf_decoder(decoder, o.out);
    record = {{"export", {{"kind", "decoder"}, {"out", o.out}}},
              {"input", {{"decoder", o.input.decoder}, {"config", decoder->config().to_json()}}}};
    spdlog::info("export: decoder '{}' -> '{}' (forward(features[N,{}]) -> sdf[N])",
                 o.input.decoder, o.out, decoder->config().input_dim);
  } else {
    throw Error("export: give --map FILE (a map, with its decoder) or --decoder FILE alone");
  }
  write_effective_config(o.out, record);
}

}  // namespace

void add_export_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Export an SDF map (--map) or a bare SDF decoder (--decoder) as TorchScript");
  cmd->footer(
      "Map module: forward(points[N,3] world) -> sdf[N]; features(points) -> [N, sum d_l];\n"
      "  sdf_and_gradient(points) -> (sdf[N], grad[N,3]); to_submap(points).\n"
      "Decoder module: forward(features[N,D]) -> sdf[N].\n"
      "Load with torch.jit.load(path) in Python or torch::jit::load(path) in C++.");
  o->input.add_options(cmd, false);
  cmd->add_option("--out", o->out, "Output TorchScript file (.pt)")->required();
  cmd->callback([&state, o] { state.action = [&state, o] { run_export(state, *o); }; });
}

}  // namespace higs::cli
