// The map + decoder flags shared by the commands that read an SDF map
// (export, query, mesh): --map FILE, --decoder FILE (default: the shipped
// weights/sdf_decoder.pt, cli/weights.h) and --allow-other-decoder.
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "core/base/config.h"
#include "models/fields/sdf_map_io.h"

namespace higs::cli {

struct SdfMapInput {
  std::string map;
  std::string decoder;  // empty = default weights
  bool allow_other_decoder = false;

  // Adds the three flags to `cmd`; --map is required when `map_required`.
  void add_options(CLI::App* cmd, bool map_required);
  // --decoder, or the default weights path (throws when that is missing).
  std::string decoder_path() const;
  // Loads the decoder and the map (eval mode, CPU); checks the decoder hash
  // unless allow_other_decoder.
  SdfMap load() const;
  // {"map": ..., "decoder": ..., "allow_other_decoder": ...} for effective configs.
  Json to_json() const;
};

}  // namespace higs::cli
