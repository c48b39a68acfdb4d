// JSON sidecars of trained weights: how a weights file was made (command,
// time, version, commit), written beside it as <weights without .pt>.json.
#pragma once
#include <string>

#include "core/base/config.h"

namespace higs::cli {

// {"name", "weights" (file name), "command", "created_utc", "version", "git_commit"}.
Json sidecar_header(const std::string& name, const std::string& weights_path);

// Writes `sidecar` atomically beside weights_path, after the weights (it
// records their weights_file_hash, so a sidecar always describes the
// weights beside it, and a pair torn by a crash between the two renames is
// detectable); returns the sidecar's path.
std::string write_sidecar(const std::string& weights_path, const Json& sidecar);

// "fnv1a64:<16 hex digits>" of the file's bytes.
std::string weights_file_hash(const std::string& weights_path);

}  // namespace higs::cli
