// higs_train: pre-training of decoders, encoders and the grounding network.
#include "cli/common/app.h"
#include "cli/common/commands.h"
#include "core/base/runtime.h"

int main(int argc, char** argv) {
  higs::use_passive_thread_waits(argv);
  CLI::App app{"HIGS training: decoders, encoders and the grounding network"};
  app.name("higs_train");
  higs::cli::AppState state;
  higs::cli::init_app(app, state);
  higs::cli::add_train_commands(app, state);
  return higs::cli::run_app(app, state, argc, argv);
}
