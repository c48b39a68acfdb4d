// Where the executables find shipped weights: $HIGS_WEIGHTS_DIR/<file> when
// that variable is set, else <exe dir>/../../weights/<file> (build/bin/x ->
// the source tree's weights/ folder).
#pragma once
#include <string>

namespace higs::cli {

// Path of weights file `file` (e.g. "sdf_decoder.pt"). Throws higs::Error
// naming the place looked at and how to point elsewhere when it is missing.
std::string default_weights_path(const std::string& file);

}  // namespace higs::cli
