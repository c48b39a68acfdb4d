// Where the executables find shipped weights: $HIGS_WEIGHTS_DIR/<file> when
// that variable is set, else <exe dir>/../../weights/<file> (build/bin/x ->
// the source tree's weights/ folder).
#pragma once
#include <string>
#include <vector>

#include "models/encoders/sdf_encoder.h"

namespace higs::cli {

// Path of weights file `file` (e.g. "sdf_decoder.pt"). Throws higs::Error
// naming the place looked at and how to point elsewhere when it is missing.
std::string default_weights_path(const std::string& file);

// `path` as it should be recorded in sidecars and result files: relative to
// the working directory when it lies inside it (e.g. "weights/x.pt"), else
// "weights/<file>" when it lies in the shipped weights folder (see
// default_weights_path), else unchanged, so that records do not carry one
// machine's folders.
std::string recorded_path(const std::string& path);

// `dir`, or the folder of the shipped SDF encoders of a `levels`-level grid
// when it is empty (each file checked as default_weights_path does); for
// higs::load_sdf_encoders.
std::string sdf_encoder_dir_or_shipped(const std::string& dir, size_t levels);

}  // namespace higs::cli
