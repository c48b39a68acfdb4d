// One entry point from a command-line dataset spec to a Dataset.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/data/dataset.h"

namespace higs {

// spec forms:
//   synth:SEED[:FRAMES]   in-memory synthetic scene (default 100 frames)
//   synthdir:PATH         folder written by write_synth_folder / higs_infer synth
//   tum:PATH  scannet:PATH  replica:PATH  7scenes:PATH  kitti:PATH
//   PATH                  format detected from the folder contents
// Throws higs::Error listing the accepted forms when the spec is not understood.
std::unique_ptr<Dataset> open_dataset(const std::string& spec);

// "synth:SEED[:FRAMES]", parsed in this one place (open_dataset and the map
// command, which adds its "synth" config section to it).
struct SynthSpec {
  uint64_t seed = 0;
  int64_t frames = -1;  // -1: not given
};
// nullopt when `spec` does not start with "synth:"; throws higs::Error (with
// the accepted forms) when SEED or FRAMES is not a whole number, e.g. "synth:3x".
std::optional<SynthSpec> parse_synth_spec(const std::string& spec);

// The loader name ("tum", "scannet", ...) a folder looks like, "" when none.
std::string detect_dataset_format(const std::string& path);

// The accepted spec forms, one per line (for help texts and errors).
std::string dataset_spec_help();

}  // namespace higs
