// higs_infer map: posed depth frames -> SDF map (map.higs), mesh (mesh.ply)
// and metrics.json; higs_infer demo: the same on synth:0 with a summary table.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "cli/common/dataset_input.h"
#include "cli/common/weights.h"
#include "core/data/open_dataset.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/output_paths.h"
#include "core/io/ply_io.h"
#include "core/viz/sdf_slice.h"
#include "models/encoders/sdf_encoder.h"
#include "models/fields/sdf_map_io.h"
#include "models/decoders/vl_decoder.h"
#include "slam/mapping/sdf_map_run.h"
#include "slam/semantics/feature_lifting.h"
#include "slam/semantics/vl_encoder_init.h"

namespace higs::cli {
namespace {

struct MapOptions {
  std::string dataset;
  std::string out;
  std::string decoder;
  int epochs = -1;  // -1 = config
  std::string init;         // "" = config map.mapping.initialisation
  std::string encoder_dir;  // "" = the shipped weights folder
  std::string semantics;    // "" = config map.mapping.vl.semantics
  std::string vl_decoder;   // "" = weights/vl_decoder.pt
  std::string storage = "exact";  // map.higs: MapStorage
  double slice_z_m = std::numeric_limits<double>::quiet_NaN();  // NaN = 40 % up the map's box
};

// sdf_slice.png: the map's SDF at one height, unobserved space grey (Fig. 5).
void write_map_slice(const std::string& path, const SdfMap& map, double z_m) {
  SdfField field = map.field("sdf_slice.png");
  const GridSpec& spec = field->grid()->spec();
  if (!std::isfinite(z_m)) z_m = spec.bounds_min.z() + 0.4 * (spec.bounds_max.z() - spec.bounds_min.z());
  write_sdf_slice_png(
      path, [&field](const torch::Tensor& p) { return field->sdf_no_grad(p); }, spec.bounds_min,
      spec.bounds_max, z_m, 0.02, [&map](const torch::Tensor& p) { return observed_mask(map, p); });
}

Json run_map(const AppState& state, const MapOptions& o) {
  const Json doc = resolve_config(state.opts, {"map", "synth"});
  SdfMapRunConfig config = SdfMapRunConfig::from_json(doc.value("map", Json::object()), "map");
  if (o.epochs >= 0) config.mapping.epochs = o.epochs;  // flags win over the config
  if (!o.init.empty()) config.mapping.initialisation = o.init;
  if (!o.semantics.empty()) config.mapping.vl.semantics = o.semantics;
  config.validate("map");
  // The outputs appear together at the end (a crash leaves the old ones);
  // an unwritable --out fails here, before any work.
  StagedFolder staged("--out", o.out, {{"--dataset", dataset_path_of(o.dataset)}, {"--decoder", o.decoder},
                                       {"--vl-decoder", o.vl_decoder}, {"--encoder-dir", o.encoder_dir}});
  const std::string decoder_path = o.decoder.empty() ? default_weights_path("sdf_decoder.pt") : o.decoder;
  SdfDecoder decoder = load_sdf_decoder(decoder_path);
  std::vector<SdfEncoder> encoders;
  if (config.mapping.initialisation == "full") {
    const size_t levels = config.mapping.grid.levels.size();
    encoders = load_sdf_encoders(sdf_encoder_dir_or_shipped(o.encoder_dir, levels), levels);
  }

  Json synth_config;
  auto ds = open_cli_dataset(o.dataset, doc, synth_config, config.mapping.vl.semantics != "off");
  spdlog::info("map: dataset '{}' ({} frames), decoder '{}'", o.dataset, ds->size(), decoder_path);
  // The VL decoder only when the field will be mapped: "on", or "auto" with
  // features in the first frame.
  VlDecoder vl_decoder{nullptr};
  std::vector<VlEncoder> vl_encoders;
  std::string vl_decoder_path;
  const std::string sem = config.mapping.vl.semantics;
  if (sem == "on" || (sem == "auto" && ds->size() > 0 && frame_has_features(ds->frame(0)))) {
    vl_decoder_path = o.vl_decoder.empty() ? default_weights_path("vl_decoder.pt") : o.vl_decoder;
    vl_decoder = load_vl_decoder(vl_decoder_path);
    if (config.mapping.initialisation == "full") {
      const std::string dir = o.encoder_dir.empty()
                                  ? std::filesystem::path(default_weights_path("vl_decoder.pt")).parent_path().string()
                                  : o.encoder_dir;
      vl_encoders = load_vl_encoders(dir, config.mapping.vl.levels.size());
    }
    spdlog::info("map: the frames carry VL features; mapping the VL field with '{}' (--semantics off skips it)",
                 vl_decoder_path);
  }
  SdfMapRunResult r = run_sdf_mapping(*ds, decoder, config, encoders, vl_decoder, vl_encoders);

  // Outputs: map, mesh, metrics, effective config.
  const auto t0 = std::chrono::steady_clock::now();
  r.map.info["dataset_spec"] = o.dataset;
  std::string map_decoder = decoder_path;
  if (config.mapping.initialisation == "no-ed") {
    // The decoder was trained with this map: it travels with it.
    map_decoder = staged.final("decoder.pt");
    save_sdf_decoder(staged.staged("decoder.pt"), r.mapping.field->decoder());
    if (r.mapping.vl_decoder) {
      vl_decoder_path = staged.final("vl_decoder.pt");
      save_vl_decoder(staged.staged("vl_decoder.pt"), r.mapping.vl_decoder);
    }
  }
  r.map.info["decoder_file"] = map_decoder;
  if (r.mapping.vl_grid) r.map.info["vl_decoder_file"] = vl_decoder_path;
  save_sdf_map(staged.staged("map.higs"), r.map, map_storage_from_name(o.storage, "--storage"));
  write_ply(staged.staged("mesh.ply"), r.mesh);
  write_map_slice(staged.staged("sdf_slice.png"), r.map, o.slice_z_m);
  Json& m = r.metrics;
  m["map_file_bytes"] = static_cast<int64_t>(std::filesystem::file_size(staged.staged("map.higs")));
  m["map_storage"] = o.storage;
  m["time_breakdown_s"]["writing"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m["time_s"] = m["time_s"].get<double>() + m["time_breakdown_s"]["writing"].get<double>();
  m["dataset"] = o.dataset;
  m["decoder"] = map_decoder;
  if (r.mapping.vl_grid) m["vl_decoder"] = vl_decoder_path;
  Json effective = {{"map", config.to_json()}};
  if (!synth_config.is_null()) effective["synth"] = synth_config;
  m["config"] = effective;
  write_file_atomic(staged.staged("metrics.json"), m.dump(2) + "\n");
  write_effective_config(staged.path(), effective);
  staged.commit();
  spdlog::info("map: wrote '{}' in {:.1f} s", o.out, m["time_s"].get<double>());
  return m;
}

std::string fmt_or_na(const Json& m, const char* key, double scale, const char* f) {
  if (!m.contains(key) || m[key].is_null()) return "n/a";
  char b[64];
  std::snprintf(b, sizeof(b), f, m[key].get<double>() * scale);
  return b;
}

void print_summary(const Json& m) {
  std::printf("\n%-28s %s\n", "HIGS demo (synth:0)", "value");
  std::printf("%-28s %s\n", "----------------------------", "------------");
  std::printf("%-28s %lld\n", "frames", static_cast<long long>(m["frames"].get<int64_t>()));
  std::printf("%-28s %lld\n", "mapping epochs",
              static_cast<long long>(m["mapping"]["epochs"].get<int64_t>()));
  std::printf("%-28s %s\n", "time total (s)", fmt_or_na(m, "time_s", 1, "%.2f").c_str());
  for (const auto& [k, v] : m["time_breakdown_s"].items()) {
    std::printf("  %-26s %.2f\n", (k + " (s)").c_str(), v.get<double>());
  }
  std::printf("%-28s %s\n", "Chamfer-L1 (cm)", fmt_or_na(m, "chamfer_l1_m", 100, "%.2f").c_str());
  std::printf("%-28s %s\n", "accuracy (cm)", fmt_or_na(m, "accuracy_m", 100, "%.2f").c_str());
  std::printf("%-28s %s\n", "completeness (cm)", fmt_or_na(m, "completeness_m", 100, "%.2f").c_str());
  std::printf("%-28s %s\n", "F-score@5cm (%)", fmt_or_na(m, "fscore", 100, "%.1f").c_str());
  std::printf("%-28s %.3f\n", "map memory (MB)", double(m["map_bytes"].get<int64_t>()) / 1e6);
  if (m.contains("vl") && m["vl"]["mean_cos_sim"].is_number()) {
    std::printf("%-28s %.3f\n", "VL cos-sim (held-out)", m["vl"]["mean_cos_sim"].get<double>());
    std::printf("%-28s %.3f\n", "  VL grid (MB)", double(m["vl"]["grid_bytes"].get<int64_t>()) / 1e6);
  }
  std::printf("%-28s %lld\n", "mesh triangles",
              static_cast<long long>(m["mesh_faces"].get<int64_t>()));
  std::fflush(stdout);
}

}  // namespace

void add_map_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<MapOptions>();
  CLI::App* cmd = app.add_subcommand(
      "map", "Map posed depth frames into an SDF map; write map.higs, mesh.ply, metrics.json");
  cmd->add_option("--dataset", o->dataset, "Dataset spec (forms below)")->required();
  cmd->footer("Dataset specs (--dataset):\n" + dataset_spec_help() +
              "\nsynth: specs also read the \"synth\" config section (image size, noise, scene).");
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--decoder", o->decoder, "SDF decoder weights (default: weights/sdf_decoder.pt)");
  cmd->add_option("--epochs", o->epochs, "Mapping epochs (default: config map.mapping.epochs, 20)")
      ->check(kNonNegative);
  cmd->add_option("--init", o->init, "Initialisation: full (encoders), no-e (random features), no-ed (also a new decoder); default: config")
      ->check(CLI::IsMember({"full", "no-e", "no-ed"}));
  cmd->add_option("--encoders", o->encoder_dir,
                  "Folder of sdf_encoder_l<k>.pt (and vl_encoder_l<k>.pt with semantics; default: weights/)");
  cmd->add_option("--semantics", o->semantics,
                  "VL field: auto (when the frames carry features), on (require them), off; default: config")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  cmd->add_option("--vl-decoder", o->vl_decoder, "VL decoder weights (default: weights/vl_decoder.pt)");
  cmd->add_option("--storage", o->storage,
                  "map.higs storage: exact (float32) or compact (8-bit features, about 1/4 of the bytes; "
                  "see higs_infer compact)")
      ->check(CLI::IsMember({"exact", "compact"}))
      ->capture_default_str();
  cmd->add_option("--slice-z", o->slice_z_m, "Height of sdf_slice.png in metres (default: 40 % up the map's box)");
  cmd->callback([&state, o] { state.action = [&state, o] { run_map(state, *o); }; });

  auto d = std::make_shared<MapOptions>();
  d->dataset = "synth:0";
  d->out = "demo_out";
  CLI::App* demo = app.add_subcommand("demo", "Map synth:0 end to end and print a summary table");
  demo->add_option("--out", d->out, "Output folder")->capture_default_str();
  demo->add_option("--decoder", d->decoder, "SDF decoder weights (default: weights/sdf_decoder.pt)");
  demo->add_option("--epochs", d->epochs, "Mapping epochs (default 20)")->check(kNonNegative);
  demo->add_option("--semantics", d->semantics, "VL field: auto, on, off (default: config, auto)")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  demo->callback([&state, d] { state.action = [&state, d] { print_summary(run_map(state, *d)); }; });
}

}  // namespace higs::cli
