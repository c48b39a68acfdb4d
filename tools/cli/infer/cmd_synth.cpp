// higs_infer synth: generate a synthetic scene and write it as a dataset
// folder (see core/dataset_synth_folder.h) with a preview strip.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "core/viz/dataset_preview.h"
#include "core/data/synth_dataset.h"
#include "core/data/synth_folder.h"
#include "core/base/file_util.h"

namespace higs::cli {
namespace {

struct SynthOptions {
  uint64_t seed = 0;
  int64_t frames = 100;
  std::string out;
  int preview_frames = 4;
};

void run_synth(const AppState& state, const SynthOptions& o, bool seed_set, bool frames_set) {
  const Json doc = resolve_config(state.opts, {"synth"});
  SynthDatasetConfig config =
      SynthDatasetConfig::from_json(doc.value("synth", Json::object()), "synth");
  if (seed_set) config.seed = o.seed;  // flags win over the config file
  if (frames_set) config.frames = o.frames;
  config.validate("synth");

  StagedFolder staged("--out", o.out);  // the folder appears complete or not at all
  const auto t0 = std::chrono::steady_clock::now();
  const SynthDataset ds(config);
  spdlog::info("synth: seed {}, {} objects, {} frames, {} utterances", config.seed,
               ds.scene().objects.size(), ds.size(), ds.utterances().utterances.size());
  SynthFolderContent content;
  content.utterances = ds.utterances();
  content.info = config.to_json();
  write_synth_folder(ds, staged.path(), content);
  if (o.preview_frames > 0) write_preview_png(ds, staged.staged("preview.png"), o.preview_frames);
  write_effective_config(staged.path(), Json{{"synth", config.to_json()}});
  staged.commit();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  spdlog::info("synth: wrote '{}' in {:.1f} s", o.out, s);
}

}  // namespace

void add_synth_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Generate a synthetic indoor scene and write it as a dataset folder");
  cmd->add_option("--seed", o->seed, "Scene seed (default: config synth.seed, 0)");
  cmd->add_option("--frames", o->frames, "Number of frames (default: config synth.frames, 100)")
      ->check(kPositive);
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--preview-frames", o->preview_frames,
                  "Frames in DIR/preview.png (0 = no preview)")
      ->check(kNonNegative)
      ->capture_default_str();
  cmd->callback([&state, o, cmd] {
    const bool seed_set = cmd->count("--seed") > 0;
    const bool frames_set = cmd->count("--frames") > 0;
    state.action = [&state, o, seed_set, frames_set] { run_synth(state, *o, seed_set, frames_set); };
  });
}

}  // namespace higs::cli
