// One entry point from a command-line dataset spec to a Dataset.
#pragma once
#include <memory>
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

// The loader name ("tum", "scannet", ...) a folder looks like, "" when none.
std::string detect_dataset_format(const std::string& path);

// The accepted spec forms, one per line (for help texts and errors).
std::string dataset_spec_help();

}  // namespace higs
