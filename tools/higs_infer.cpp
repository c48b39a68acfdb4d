// higs_infer: mapping, SLAM, querying and evaluation on scenes.
#include "cli/common/app.h"
#include "cli/common/commands.h"
#include "core/base/runtime.h"

int main(int argc, char** argv) {
  higs::use_passive_thread_waits(argv);
  CLI::App app{"HIGS: hierarchical implicit grids for joint geometric and semantic 3D mapping"};
  app.name("higs_infer");
  higs::cli::AppState state;
  higs::cli::init_app(app, state);
  higs::cli::add_infer_commands(app, state);
  return higs::cli::run_app(app, state, argc, argv);
}
