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
// unchanged, so that records do not carry one machine's folders.
std::string recorded_path(const std::string& path);

// The SDF initialisation encoders of a `levels`-level grid:
// DIR/sdf_encoder_l1.pt (coarse) .. l<levels>.pt, or the shipped ones when
// `dir` is empty.
std::vector<SdfEncoder> load_sdf_encoders(const std::string& dir, size_t levels);

}  // namespace higs::cli
