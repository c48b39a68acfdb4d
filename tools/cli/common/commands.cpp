#include "cli/common/commands.h"

namespace higs::cli {

// Defined in cmd_<name>.cpp.
void add_synth_command(CLI::App& app, AppState& state);
void add_map_command(CLI::App& app, AppState& state);  // map and demo
void add_export_command(CLI::App& app, AppState& state);
void add_compact_command(CLI::App& app, AppState& state);
void add_query_command(CLI::App& app, AppState& state);
void add_mesh_command(CLI::App& app, AppState& state);
void add_eval_command(CLI::App& app, AppState& state);
void add_render_command(CLI::App& app, AppState& state);
void add_slam_command(CLI::App& app, AppState& state);
void add_localize_command(CLI::App& app, AppState& state);
void add_eval_traj_command(CLI::App& app, AppState& state);
void add_align_command(CLI::App& app, AppState& state);
void add_ground_command(CLI::App& app, AppState& state);
void add_train_decoder_command(CLI::App& app, AppState& state);
void add_train_encoder_command(CLI::App& app, AppState& state);
void add_train_grounding_command(CLI::App& app, AppState& state);

void add_infer_commands(CLI::App& app, AppState& state) {
  add_synth_command(app, state);
  add_map_command(app, state);
  add_export_command(app, state);
  add_compact_command(app, state);
  add_query_command(app, state);
  add_mesh_command(app, state);
  add_eval_command(app, state);
  add_render_command(app, state);
  add_slam_command(app, state);
  add_localize_command(app, state);
  add_eval_traj_command(app, state);
  add_align_command(app, state);
  add_ground_command(app, state);
}

void add_train_commands(CLI::App& app, AppState& state) {
  add_train_decoder_command(app, state);
  add_train_encoder_command(app, state);
  add_train_grounding_command(app, state);
}

}  // namespace higs::cli
