// Weight files of the project's modules (decoders, encoders): a torch archive
// holding the parameters plus two strings, "kind" (what the file holds) and
// "config" (the module's config JSON), so a file rebuilds its own module.
// Written atomically; every loading error names the file.
#pragma once
#include <torch/nn/module.h>
#include <torch/serialize/input-archive.h>

#include <functional>
#include <string>

#include "core/base/config.h"

namespace higs {

void save_module_file(const std::string& path, const torch::nn::Module& module,
                      const std::string& kind, const Json& config);

// Reads `path`, checks that it holds `kind` (`what` names it in errors, e.g.
// "decoder"), then calls load(config, archive): build the module from the
// config and load its parameters from the archive. Throws higs::Error.
void read_module_file(
    const std::string& path, const std::string& kind, const std::string& what,
    const std::function<void(const Json& config, torch::serialize::InputArchive& archive)>& load);

}  // namespace higs
