// higs_train encoder --feature sdf|vl: pre-trains one initialisation encoder
// per grid level through the frozen pre-trained decoder (SDF:
// train/encoder/encoder_training.h; VL: train/encoder/vl_encoder_training.h)
// and writes sdf_encoder_l<k>.pt / vl_encoder_l<k>.pt (k = 1 coarsest) plus a
// JSON sidecar for each.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "cli/common/app.h"
#include "core/base/output_paths.h"
#include "cli/common/sidecar.h"
#include "cli/train/training_sidecar.h"
#include "cli/common/weights.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/map/map_file.h"
#include "slam/semantics/vl_encoder_init.h"
#include "train/encoder/encoder_training.h"
#include "train/encoder/vl_encoder_training.h"

namespace higs::cli {
namespace {

struct TrainEncoderOptions {
  std::string feature = "sdf";
  std::string out_dir = "weights";
  std::string decoder;
  int epochs = -1;  // per level; -1 = config
  bool resume = false;
};

void run_train_vl_encoder(const AppState& state, const TrainEncoderOptions& o) {
  const Json doc = resolve_config(state.opts, {"train_vl_encoder"});
  VlEncoderTrainingConfig config = VlEncoderTrainingConfig::from_json(
      doc.value("train_vl_encoder", Json::object()), "train_vl_encoder");
  if (o.epochs >= 0) config.epochs = o.epochs;
  config.validate("train_vl_encoder");
  const std::string decoder_path = o.decoder.empty() ? default_weights_path("vl_decoder.pt") : o.decoder;
  VlDecoder decoder = load_vl_decoder(decoder_path);
  make_dirs(o.out_dir);
  require_writable_file("--out-dir", o.out_dir + "/.probe");  // before training, not after
  const std::filesystem::path dir(o.out_dir);
  const VlEncoderTrainingResult r = train_vl_encoders(config, decoder, (dir / "vl_encoder.ckpt").string(), o.resume);
  for (size_t l = 0; l < r.encoders.size(); ++l) {
    const std::string path = (dir / vl_encoder_file_name(l)).string();
    VlEncoder encoder = r.encoders[l];
    save_vl_encoder(path, encoder);
    Json sidecar = sidecar_header("vl_encoder_l" + std::to_string(l + 1), path);
    sidecar.update({
        {"level", l},
        {"decoder", {{"file", recorded_path(decoder_path)}, {"content_hash", module_content_hash(*decoder)}}},
        {"data", training_rooms_record(config, "synthetic rooms with simulated per-mask VL features (core/synth/semantics.h)")},
        {"config", config.to_json()},
        {"final_metrics", {{"epochs", r.epochs_done},
                           {"loss", r.epoch_loss.empty() ? Json(nullptr) : Json(r.epoch_loss.back())},
                           {"held_out_cos_sim_both_levels", r.held_out_cos},
                           {"held_out_cos_sim_zero_features", r.zero_cos}}},
        {"loss_history", r.epoch_loss},
        {"resumed_from_epoch", r.resumed_from_epoch},
        {"time_s", {{"render", r.data_time_s}, {"train_all_levels", r.train_time_s}}}});
    write_sidecar(path, sidecar);
  }
  spdlog::info("train VL encoders: wrote {}/vl_encoder_l*.pt (held-out cos-sim {:.4f}, zero features {:.4f})",
               o.out_dir, r.held_out_cos, r.zero_cos);
}

void run_train_encoder(const AppState& state, const TrainEncoderOptions& o) {
  if (o.feature != "sdf" && o.feature != "vl") {
    throw Error("higs_train encoder: --feature '" + o.feature + "' is not an encoder; use sdf or vl");
  }
  if (o.feature == "vl") return run_train_vl_encoder(state, o);
  const Json doc = resolve_config(state.opts, {"train_encoder"});
  EncoderTrainingConfig config =
      EncoderTrainingConfig::from_json(doc.value("train_encoder", Json::object()), "train_encoder");
  if (o.epochs >= 0) config.epochs_per_level = o.epochs;  // flags win over the config
  config.validate("train_encoder");
  const std::string decoder_path = o.decoder.empty() ? default_weights_path("sdf_decoder.pt") : o.decoder;
  SdfDecoder decoder = load_sdf_decoder(decoder_path);

  make_dirs(o.out_dir);
  require_writable_file("--out-dir", o.out_dir + "/.probe");  // before training, not after
  const std::filesystem::path dir(o.out_dir);
  const std::string checkpoint = (dir / "sdf_encoder.ckpt").string();
  const EncoderTrainingResult r = train_sdf_encoders(config, decoder, checkpoint, o.resume);
  for (size_t l = 0; l < r.encoders.size(); ++l) {
    const std::string path = (dir / ("sdf_encoder_l" + std::to_string(l + 1) + ".pt")).string();
    SdfEncoder encoder = r.encoders[l];
    save_sdf_encoder(path, encoder);
    const auto& loss = r.epoch_loss[l];
    Json sidecar = sidecar_header("sdf_encoder_l" + std::to_string(l + 1), path);
    sidecar.update({
        {"level", l},
        {"decoder", {{"file", recorded_path(decoder_path)}, {"content_hash", module_content_hash(*decoder)}}},
        {"data", training_rooms_record(config, "synthetic rooms (core/dataset_synth.h)")},
        {"config", config.to_json()},
        {"final_metrics", {{"epochs", loss.size()},
                           {"loss", loss.empty() ? Json(nullptr) : Json(loss.back())},
                           {"zero_init_loss", r.zero_init_loss[l]}}},
        {"loss_history", loss},
        {"resumed_from", {{"level", r.resumed_level}, {"epoch", r.resumed_epoch}}},
        {"time_s", {{"render", r.data_time_s}, {"train_all_levels", r.train_time_s}}}});
    const std::string sc = write_sidecar(path, sidecar);
    spdlog::info("train encoder: wrote '{}' and '{}' (final loss {}, zero-init loss {})", path, sc,
                 sidecar["final_metrics"]["loss"].dump(), r.zero_init_loss[l]);
  }
}

}  // namespace

void add_train_encoder_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<TrainEncoderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "encoder", "Pre-train the map-initialisation encoders, level by level (Sec. 4.2, App. B.2)");
  cmd->add_option("--feature", o->feature, "Which encoders: sdf or vl")->capture_default_str();
  cmd->add_option("--out-dir", o->out_dir, "Folder of <feature>_encoder_l<k>.pt and their sidecars")
      ->capture_default_str();
  cmd->add_option("--decoder", o->decoder, "Frozen decoder (default: weights/<feature>_decoder.pt)");
  cmd->add_option("--epochs", o->epochs,
                  "Epochs (sdf: per level, config train_encoder.epochs_per_level; vl: train_vl_encoder.epochs)")
      ->check(kNonNegative);
  cmd->add_flag("--resume", o->resume, "Continue from OUT_DIR/<feature>_encoder.ckpt");
  cmd->callback([&state, o] { state.action = [&state, o] { run_train_encoder(state, *o); }; });
}

}  // namespace higs::cli
