// JSON sidecars of trained weights: how a weights file was made (command,
// time, version, commit), written beside it as <weights without .pt>.json.
#pragma once
#include <string>

#include "core/base/config.h"

namespace higs::cli {

// {"name", "weights" (file name), "command", "created_utc", "version", "git_commit"}.
Json sidecar_header(const std::string& name, const std::string& weights_path);

// Writes `sidecar` atomically beside weights_path; returns the sidecar's path.
std::string write_sidecar(const std::string& weights_path, const Json& sidecar);

}  // namespace higs::cli
