// higs_train grounding: trains the SDF-guided grounding network (Sec. 3.3.1,
// App. B.3; train/grounding/grounding_training.h) on synthetic rooms mapped
// once by our pipeline and cached, and writes the weights plus a JSON
// sidecar. Data-parallel when started as several processes with RANK /
// WORLD_SIZE / MASTER_ADDR / MASTER_PORT (train/common/distributed.h); rank
// 0 writes the checkpoint, the weights and the sidecar.
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "cli/common/sidecar.h"
#include "cli/common/weights.h"
#include "cli/train/training_sidecar.h"
#include "core/base/error.h"
#include "core/base/output_paths.h"
#include "slam/semantics/vl_encoder_init.h"
#include "train/grounding/grounding_training.h"

namespace higs::cli {
namespace {

struct TrainGroundingOptions {
  std::string out;  // "" = weights/grounding.pt (grounding_no_sdf.pt with --no-sdf, grounding_cloud.pt with --input cloud)
  std::string cache_dir;
  std::string input;  // "" = config train_grounding.input.kind
  bool no_sdf = false;
  int epochs = -1;
  bool resume = false;
  std::string from;  // fine-tuning: start from these weights
};

void run_train_grounding(const AppState& state, TrainGroundingOptions o) {
  const Json doc = resolve_config(state.opts, {"train_grounding"});
  GroundingTrainingConfig config =
      GroundingTrainingConfig::from_json(doc.value("train_grounding", Json::object()), "train_grounding");
  if (o.epochs >= 0) {
    config.epochs = o.epochs;
    config.swa_epochs = std::min(config.swa_epochs, config.epochs);
  }
  if (!o.input.empty()) config.input.kind = o.input;
  if (o.no_sdf || config.input.kind == "cloud") config.net.use_sdf = false;
  GroundingNet initial{nullptr};
  if (!o.from.empty()) {
    initial = load_grounding_net(o.from);
    if (initial->config().use_sdf != config.net.use_sdf) {
      throw Error("higs_train grounding: '" + o.from + "' is a network " +
                  (initial->config().use_sdf ? "with" : "without") + " SDF features; this run is " +
                  (config.net.use_sdf ? "with" : "without") + " (--no-sdf, --input cloud)");
    }
  }
  config.validate("train_grounding");
  const std::string name = config.input.kind == "cloud" ? "grounding_cloud"
                           : config.net.use_sdf         ? "grounding"
                                                        : "grounding_no_sdf";
  if (o.out.empty()) o.out = "weights/" + name + ".pt";
  if (o.cache_dir.empty()) o.cache_dir = default_grounding_cache_dir();
  const DistributedContext engine = DistributedContext::from_environment(std::chrono::seconds(3600));
  if (engine.primary()) require_writable_file("--out", o.out);  // before hours of training, not after
  RoomMappers mappers;
  mappers.decoder = load_sdf_decoder(default_weights_path("sdf_decoder.pt"));
  mappers.encoders = load_sdf_encoders(sdf_encoder_dir_or_shipped("", 2), 2);
  const std::string vl_path = default_weights_path("vl_decoder.pt");
  mappers.vl_decoder = load_vl_decoder(vl_path);
  mappers.vl_encoders = load_vl_encoders(std::filesystem::path(vl_path).parent_path().string(), 2);

  const GroundingTrainingResult r =
      train_grounding(config, mappers, o.cache_dir, o.out + ".ckpt", o.resume, engine, initial);
  if (!engine.primary()) return;
  GroundingNet net = r.net;
  save_grounding_net(o.out, net);
  Json history = Json::array();
  for (const auto& e : r.history) history.push_back(e.to_json());
  GroundingTrainingConfig recorded = config;
  recorded.net = net->config();  // with the vocabulary the run built
  Json sidecar = sidecar_header(name, o.out);
  sidecar.update({
      {"data", training_rooms_record(config, config.input.kind == "cloud"
                                                 ? "raw lifted clouds of synthetic rooms voxelised at the fine voxel, "
                                                   "referring expressions of core/synth/referring.h"
                                                 : "synthetic rooms mapped by run_sdf_mapping (SDF + VL), "
                                                   "referring expressions of core/synth/referring.h")},
      {"config", recorded.to_json()},
      {"world_size", engine.world_size()},
      {"rooms", {{"train", r.train_rooms}, {"val", r.val_rooms}, {"train_utterances", r.utterances},
                 {"train_utterances_unseen_target", r.unseen_target_utterances}}},
      {"final_metrics", {{"epochs", r.epochs_done},
                         {"loss", r.history.empty() ? Json(nullptr) : r.history.back().to_json()},
                         {"validation", r.validation.to_json()},
                         {"training", r.training.to_json()}}},
      {"loss_history", history},
      {"resumed_from_epoch", r.resumed_from_epoch},
      {"initialised_from", o.from.empty() ? Json(nullptr) : Json{{"file", o.from}, {"weights_file_hash", weights_file_hash(o.from)}}},
      {"time_s", {{"rooms", r.data_time_s}, {"train", r.train_time_s}}}});
  const std::string sc = write_sidecar(o.out, sidecar);
  spdlog::info("train grounding: wrote '{}' and '{}' (validation Acc@25 {:.3f}, Acc@50 {:.3f})", o.out, sc,
               r.validation.all.acc25(), r.validation.all.acc50());
}

}  // namespace

void add_train_grounding_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<TrainGroundingOptions>();
  CLI::App* cmd = app.add_subcommand(
      "grounding", "Train the SDF-guided grounding network on synthetic referring expressions (Sec. 3.3.1, App. B.3)");
  cmd->add_option("--out", o->out,
                  "Weights file (default: weights/grounding.pt, with --no-sdf weights/grounding_no_sdf.pt; "
                  "sidecar: same name with .json; checkpoint: OUT.ckpt)");
  cmd->add_option("--cache-dir", o->cache_dir,
                  "Folder of the rooms' cached maps (default: $HIGS_CACHE_DIR/grounding_rooms, else "
                  "~/.cache/higs/grounding_rooms)");
  cmd->add_flag("--no-sdf", o->no_sdf, "The ablation: no SDF features in the encoder or the decoder");
  cmd->add_option("--input", o->input,
                  "Network input: map (the rooms' fine VL level, default) or cloud (their raw lifted clouds voxelised "
                  "at the fine voxel, Table 2's raw-point-cloud row; implies --no-sdf)")
      ->check(CLI::IsMember({"map", "cloud"}));
  cmd->add_option("--epochs", o->epochs, "Epochs (default: config train_grounding.epochs)")->check(kNonNegative);
  cmd->add_flag("--resume", o->resume, "Continue from the checkpoint OUT.ckpt");
  cmd->add_option("--from", o->from,
                  "Fine-tune: start from these weights (their config and vocabulary) with a fresh optimiser, e.g. "
                  "to adapt a network to maps of a new VL decoder")
      ->check(CLI::ExistingFile);
  cmd->callback([&state, o] { state.action = [&state, o] { run_train_grounding(state, *o); }; });
}

}  // namespace higs::cli
