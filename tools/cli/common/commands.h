// Subcommand registration. Each subcommand lives in tools/cli/cmd_<name>.cpp
// and only parses its flags and calls the libraries.
#pragma once
#include "cli/common/app.h"

namespace higs::cli {

void add_infer_commands(CLI::App& app, AppState& state);
void add_train_commands(CLI::App& app, AppState& state);

}  // namespace higs::cli
