// Training checkpoints: a torch archive plus a "meta" JSON record (epoch,
// seeds, settings, history), written atomically so a crash never leaves a
// half-written file.
#pragma once
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <string>

#include "core/base/config.h"

namespace higs {

// Adds `meta` to `archive` and writes it to `path` atomically.
void write_checkpoint(const std::string& path, torch::serialize::OutputArchive& archive, const Json& meta);

// Opens `path` into `archive` and returns its meta record. `what` names the
// kind in errors (e.g. "decoder-training"). Throws higs::Error when the file
// is missing or is not such a checkpoint.
Json open_checkpoint(const std::string& path, const std::string& what,
                     torch::serialize::InputArchive& archive);

// Throws higs::Error "<where> was made with <what> <found>, the config asks
// for <expected>" when meta[key] differs from `expected` (or is missing).
void require_checkpoint_meta(const Json& meta, const char* key, const Json& expected, const std::string& what,
                             const std::string& where);

}  // namespace higs
