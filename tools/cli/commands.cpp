#include "cli/commands.h"

namespace higs::cli {

void add_infer_commands(CLI::App& app, AppState& state) {}

void add_train_commands(CLI::App& app, AppState& state) {}

}  // namespace higs::cli
