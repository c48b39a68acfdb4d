// higs_train decoder --feature sdf|vl: pre-trains the SDF decoder
// (train/decoder/decoder_training.h) or the VL decoder
// (train/decoder/vl_decoder_training.h) over many synthetic rooms and writes
// the weights plus a JSON sidecar describing how they were made.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sidecar.h"
#include "cli/train/training_sidecar.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/version.h"
#include "train/decoder/decoder_training.h"
#include "train/decoder/vl_decoder_training.h"

namespace higs::cli {
namespace {

struct TrainDecoderOptions {
  std::string feature = "sdf";
  std::string out;  // "" = weights/<feature>_decoder.pt
  int epochs = -1;  // -1 = config
  bool resume = false;
};

void run_train_vl_decoder(const AppState& state, const TrainDecoderOptions& o) {
  const Json doc = resolve_config(state.opts, {"train_vl_decoder"});
  VlDecoderTrainingConfig config = VlDecoderTrainingConfig::from_json(
      doc.value("train_vl_decoder", Json::object()), "train_vl_decoder");
  if (o.epochs >= 0) config.epochs_per_chunk = o.epochs;
  config.validate("train_vl_decoder");
  const std::string checkpoint = o.out + ".ckpt";
  const VlDecoderTrainingResult r = train_vl_decoder(config, checkpoint, o.resume);
  VlDecoder decoder = r.decoder;
  save_vl_decoder(o.out, decoder);
  auto last = [](const std::vector<double>& v) { return v.empty() ? Json(nullptr) : Json(v.back()); };
  Json sidecar = sidecar_header("vl_decoder", o.out);
  sidecar.update({
      {"data", training_rooms_record(config, "synthetic rooms with simulated per-mask VL features (core/synth/semantics.h)")},
      {"config", config.to_json()},
      {"final_metrics", {{"chunks", r.chunks_done},
                         {"cosine_cost", last(r.chunk_loss)},
                         {"held_out_cos_sim", last(r.chunk_held_out_cos)}}},
      {"chunk_cosine_cost", r.chunk_loss},
      {"chunk_held_out_cos_sim", r.chunk_held_out_cos},
      {"resumed_from_chunk", r.resumed_from_chunk},
      {"time_s", {{"render", r.data_time_s}, {"train", r.train_time_s}}}});
  const std::string sc = write_sidecar(o.out, sidecar);
  spdlog::info("train VL decoder: wrote '{}' and '{}' (held-out cos-sim {})", o.out, sc,
               sidecar["final_metrics"]["held_out_cos_sim"].dump());
}

void run_train_decoder(const AppState& state, TrainDecoderOptions o) {
  if (o.feature != "sdf" && o.feature != "vl") {
    throw Error("higs_train decoder: --feature '" + o.feature + "' is not a decoder; use sdf or vl");
  }
  if (o.out.empty()) o.out = "weights/" + o.feature + "_decoder.pt";
  require_writable_file("--out", o.out);  // before hours of training, not after
  if (o.feature == "vl") return run_train_vl_decoder(state, o);
  const Json doc = resolve_config(state.opts, {"train_decoder"});
  DecoderTrainingConfig config =
      DecoderTrainingConfig::from_json(doc.value("train_decoder", Json::object()), "train_decoder");
  if (o.epochs >= 0) config.epochs = o.epochs;  // flags win over the config
  config.validate("train_decoder");

  const std::string checkpoint = o.out + ".ckpt";
  const DecoderTrainingResult r = train_sdf_decoder(config, checkpoint, o.resume);
  SdfDecoder decoder = r.decoder;
  save_sdf_decoder(o.out, decoder);

  auto last = [](const std::vector<double>& v) { return v.empty() ? Json(nullptr) : Json(v.back()); };
  Json sidecar = sidecar_header("sdf_decoder", o.out);
  sidecar.update({
      {"data", training_rooms_record(config, "synthetic rooms (core/dataset_synth.h)")},
      {"config", config.to_json()},
      {"final_metrics", {{"epochs", r.epochs_done},
                         {"loss", last(r.epoch_loss)},
                         {"near_surface_loss", last(r.epoch_near_surface)},
                         {"free_space_loss", last(r.epoch_free_space)}}},
      {"loss_history", r.epoch_loss},
      {"resumed_from_epoch", r.resumed_from_epoch},
      {"time_s", {{"render", r.data_time_s}, {"train", r.train_time_s}}}});
  const std::string sc = write_sidecar(o.out, sidecar);
  spdlog::info("train decoder: wrote '{}' and '{}' (final loss {})", o.out, sc,
               sidecar["final_metrics"]["loss"].dump());
}

}  // namespace

void add_train_decoder_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<TrainDecoderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "decoder", "Pre-train a decoder over many synthetic rooms (App. B.1 of the paper)");
  cmd->add_option("--feature", o->feature, "Which decoder: sdf or vl")->capture_default_str();
  cmd->add_option("--out", o->out, "Weights file (default: weights/<feature>_decoder.pt; sidecar: same name with .json)");
  cmd->add_option("--epochs", o->epochs,
                  "Epochs (default: config train_decoder.epochs; vl: train_vl_decoder.epochs_per_chunk)")
      ->check(kNonNegative);
  cmd->add_flag("--resume", o->resume, "Continue from the checkpoint OUT.ckpt");
  cmd->callback([&state, o] { state.action = [&state, o] { run_train_decoder(state, *o); }; });
}

}  // namespace higs::cli
