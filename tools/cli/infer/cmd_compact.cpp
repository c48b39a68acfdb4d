// higs_infer compact: rewrite a .higs map in another storage
// (core/map/map_file.h's MapStorage): compact (8-bit features, occupancy
// bits; about a quarter of the bytes) or back to exact (float32). Prints the
// bytes per grid before and after and the largest rounding of a feature.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "core/base/config.h"
#include "core/base/output_paths.h"
#include "core/map/map_file.h"

namespace higs::cli {
namespace {

struct CompactOptions {
  std::string map;
  std::string out;
  std::string storage = "compact";
};

// The largest |rounding| compact storage makes in a grid's features: half the
// widest column step over its levels, step = (max - min) / 255 (grid_codec.h).
double largest_rounding(const HierarchicalGrid& grid) {
  double half_step = 0;
  for (int l = 0; l < grid->num_levels(); ++l) {
    const torch::Tensor f = grid->level_features(l).detach();
    if (f.numel() == 0) continue;
    half_step = std::max(half_step, 0.5 * ((f.amax(0) - f.amin(0)) / 255.0).max().item<double>());
  }
  return half_step;
}

void run_compact(const AppState& state, const CompactOptions& o) {
  resolve_config(state.opts, {});  // no settings of its own; rejects stray --set sections
  const MapStorage storage = map_storage_from_name(o.storage, "--storage");
  require_output_file("--out", o.out, {{"--map", o.map}});
  const HigsMap map = load_map(o.map);
  save_map(o.out, map, storage);
  load_map(o.out);  // the new file reads back, checksums and shapes checked
  const auto in_bytes = static_cast<int64_t>(std::filesystem::file_size(o.map));
  const auto out_bytes = static_cast<int64_t>(std::filesystem::file_size(o.out));
  std::printf("%-8s %-10s %12s %12s %14s\n", "submap", "grid", "rows", "tensor MB", "max rounding");
  Json grids = Json::array();
  for (size_t s = 0; s < map.submaps.size(); ++s) {
    for (const auto& [name, grid] : map.submaps[s].grids) {
      int64_t rows = 0;
      for (int l = 0; l < grid->num_levels(); ++l) rows += grid->num_feature_rows(l);
      const double rounding = storage == MapStorage::compact ? largest_rounding(grid) : 0.0;
      std::printf("%-8zu %-10s %12lld %12.3f %14.3g\n", s, name.c_str(), static_cast<long long>(rows),
                  double(grid->total_memory_bytes()) / 1e6, rounding);
      grids.push_back({{"submap", s}, {"grid", name}, {"rows", rows},
                       {"tensor_bytes", grid->total_memory_bytes()}, {"max_rounding", rounding}});
    }
  }
  std::printf("file: %.3f MB -> %.3f MB (%s, x%.2f smaller)\n", double(in_bytes) / 1e6, double(out_bytes) / 1e6,
              map_storage_name(storage), out_bytes > 0 ? double(in_bytes) / double(out_bytes) : 0.0);
  write_effective_config(o.out, {{"compact", {{"map", o.map}, {"storage", map_storage_name(storage)},
                                              {"bytes_in", in_bytes}, {"bytes_out", out_bytes},
                                              {"grids", grids}}}});
  spdlog::info("compact: '{}' -> '{}' ({} storage)", o.map, o.out, map_storage_name(storage));
}

}  // namespace

void add_compact_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<CompactOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compact", "Rewrite a .higs map with 8-bit features and occupancy bits (about 1/4 of the bytes), or back");
  cmd->footer(
      "compact storage: every feature column of every level is stored as 8-bit codes between its minimum\n"
      "  and maximum (a value moves by at most half of (max - min) / 255); a sparse level's lookup tensor\n"
      "  as one bit per lattice vertex. The file is read like any map (features come back as float32).\n"
      "exact storage: float32 features and int32 lookup tensors, as map writes them by default.");
  cmd->add_option("--map", o->map, "Input .higs map")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out, "Output .higs map")->required();
  cmd->add_option("--storage", o->storage, "Storage of the output")
      ->check(CLI::IsMember({"exact", "compact"}))
      ->capture_default_str();
  cmd->callback([&state, o] { state.action = [&state, o] { run_compact(state, *o); }; });
}

}  // namespace higs::cli
