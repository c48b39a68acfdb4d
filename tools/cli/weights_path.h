// Where the shipped pre-trained weights are found at run time: the folder
// named by HIGS_WEIGHTS_DIR, else the source tree's weights/ seen from the
// executable (build/bin/<exe> -> ../../weights), else the current folder's
// weights/.
#pragma once
#include <string>

namespace higs::cli {

// Path of weights/<name>; throws higs::Error listing the places searched
// when the file is in none of them.
std::string find_weights(const std::string& name);

}  // namespace higs::cli
