// higs_infer export: write an SDF map (with its VL field when a VL decoder is
// given), a bare SDF decoder or a bare VL decoder as a TorchScript module
// (models/export/torchscript_export.h) that torch.jit.load reads in Python
// or C++ without HIGS.
#include <spdlog/spdlog.h>

#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sdf_map_input.h"
#include "core/base/error.h"
#include "models/decoders/vl_decoder.h"
#include "models/export/torchscript_export.h"

namespace higs::cli {
namespace {

struct ExportOptions {
  SdfMapInput input;
  std::string vl_decoder;  // with --map: also export the VL field; alone: the bare VL decoder
  std::string out;
};

void run_export(const AppState& state, const ExportOptions& o) {
  resolve_config(state.opts, {});  // no settings of its own; rejects stray --set sections
  require_output_file("--out", o.out, {{"--map", o.input.map}, {"--decoder", o.input.decoder},
                                      {"--vl-decoder", o.vl_decoder}});
  Json record;
  if (!o.input.map.empty()) {
    const SdfMap map = o.input.load();
    VlDecoder vl{nullptr};
    if (!o.vl_decoder.empty()) {
      vl = load_vl_decoder(o.vl_decoder);
      vl->eval();
    } else if (map.has_vl()) {
      spdlog::warn("export: '{}' has a VL grid; give --vl-decoder FILE to export vl(points) too", o.input.map);
    }
    export_sdf_map(map, o.out, vl, o.input.allow_other_decoder);
    record = {{"export", {{"kind", "map"}, {"out", o.out}, {"has_vl", bool(vl)}}}, {"input", o.input.to_json()}};
    if (vl) record["input"]["vl_decoder"] = o.vl_decoder;
    spdlog::info("export: map '{}' -> '{}' (forward(points[N,3]) -> sdf[N], features(points){})", o.input.map,
                 o.out, vl ? ", vl(points) -> [N,768], vl_features, vl_observed" : "");
  } else if (!o.input.decoder.empty() && !o.vl_decoder.empty()) {
    throw Error("export: without --map, give one of --decoder FILE or --vl-decoder FILE");
  } else if (!o.input.decoder.empty()) {
    SdfDecoder decoder = load_sdf_decoder(o.input.decoder);
    export_sdf_decoder(decoder, o.out);
    record = {{"export", {{"kind", "decoder"}, {"out", o.out}}},
              {"input", {{"decoder", o.input.decoder}, {"config", decoder->config().to_json()}}}};
    spdlog::info("export: decoder '{}' -> '{}' (forward(features[N,{}]) -> sdf[N])",
                 o.input.decoder, o.out, decoder->config().input_dim);
  } else if (!o.vl_decoder.empty()) {
    VlDecoder vl = load_vl_decoder(o.vl_decoder);
    export_vl_decoder(vl, o.out);
    record = {{"export", {{"kind", "vl_decoder"}, {"out", o.out}}},
              {"input", {{"vl_decoder", o.vl_decoder}, {"config", vl->config().to_json()}}}};
    spdlog::info("export: VL decoder '{}' -> '{}' (forward(features[N,{}]) -> [N,{}])", o.vl_decoder, o.out,
                 vl->config().input_dim, vl->config().output_dim);
  } else {
    throw Error("export: give --map FILE (a map, with its decoder; --vl-decoder FILE adds its VL field), "
                "--decoder FILE or --vl-decoder FILE alone");
  }
  write_effective_config(o.out, record);
}

}  // namespace

void add_export_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Export an SDF map (--map), a bare SDF decoder (--decoder) or a bare VL decoder (--vl-decoder) as TorchScript");
  cmd->footer(
      "Map module: forward(points[N,3] world) -> sdf[N]; features(points) -> [N, sum d_l];\n"
      "  sdf_and_gradient(points) -> (sdf[N], grad[N,3]); to_submap(points).\n"
      "Decoder module: forward(features[N,D]) -> sdf[N].\n"
      "With --vl-decoder and a map with a VL grid: vl(points) -> [N,768] unit features,\n"
      "  vl_features(points) -> [N,128], vl_observed(points) -> [N] bool; attribute has_vl.\n"
      "VL decoder module: forward(features[N,128]) -> [N,768].\n"
      "Load with torch.jit.load(path) in Python or torch::jit::load(path) in C++.");
  o->input.add_options(cmd, false);
  cmd->add_option("--vl-decoder", o->vl_decoder,
                  "VL decoder weights: with --map, also export the map's VL field (vl, vl_features, "
                  "vl_observed); alone, export the bare VL decoder")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output TorchScript file (.pt)")->required();
  cmd->callback([&state, o] { state.action = [&state, o] { run_export(state, *o); }; });
}

}  // namespace higs::cli
