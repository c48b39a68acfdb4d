// higs_train decoder --feature sdf: pre-trains the SDF decoder over many
// synthetic rooms (train/decoder_training.h) and writes the weights plus a
// JSON sidecar describing how they were made.
#include <spdlog/spdlog.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <memory>

#include "cli/app.h"
#include "core/error.h"
#include "core/file_util.h"
#include "core/version.h"
#include "train/decoder_training.h"

namespace higs::cli {
namespace {

struct TrainDecoderOptions {
  std::string feature = "sdf";
  std::string out = "weights/sdf_decoder.pt";
  int epochs = -1;  // -1 = config
  bool resume = false;
};

// The command line as typed (for the sidecar), from /proc/self/cmdline.
std::string command_line() {
  std::string raw;
  try {
    raw = read_file("/proc/self/cmdline");
  } catch (const Error&) {
    return "higs_train decoder";
  }
  std::string out;
  for (char ch : raw) out += ch == '\0' ? ' ' : ch;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof(b), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

void run_train_decoder(const AppState& state, const TrainDecoderOptions& o) {
  if (o.feature != "sdf") {
    throw Error("higs_train decoder: --feature '" + o.feature + "' is not trained by this command; "
                "use --feature sdf");
  }
  const Json doc = resolve_config(state.opts, {"train_decoder"});
  DecoderTrainingConfig config =
      DecoderTrainingConfig::from_json(doc.value("train_decoder", Json::object()), "train_decoder");
  if (o.epochs >= 0) config.epochs = o.epochs;  // flags win over the config
  config.validate("train_decoder");

  const std::string checkpoint = o.out + ".ckpt";
  const DecoderTrainingResult r = train_sdf_decoder(config, checkpoint, o.resume);
  SdfDecoder decoder = r.decoder;
  save_sdf_decoder(o.out, decoder);

  const std::string command = command_line();
  Json seeds = Json::array();
  for (auto s : config.seeds()) seeds.push_back(s);
  auto last = [](const std::vector<double>& v) { return v.empty() ? Json(nullptr) : Json(v.back()); };
  const Json sidecar = {
      {"name", "sdf_decoder"},
      {"weights", std::filesystem::path(o.out).filename().string()},
      {"command", command},
      {"created_utc", utc_now()},
      {"version", version()},
      {"git_commit", git_hash()},
      {"data", {{"kind", "synthetic rooms (core/dataset_synth.h)"},
                {"train_seeds", seeds},
                {"evaluation_seeds", "0..99 (never used for training)"},
                {"frames_per_scene", config.frames_per_scene},
                {"image", std::to_string(config.width) + "x" + std::to_string(config.height)}}},
      {"config", config.to_json()},
      {"final_metrics", {{"epochs", r.epochs_done},
                         {"loss", last(r.epoch_loss)},
                         {"near_surface_loss", last(r.epoch_near_surface)},
                         {"free_space_loss", last(r.epoch_free_space)}}},
      {"loss_history", r.epoch_loss},
      {"resumed_from_epoch", r.resumed_from_epoch},
      {"time_s", {{"render", r.data_time_s}, {"train", r.train_time_s}}}};
  std::filesystem::path sc(o.out);
  sc.replace_extension(".json");
  write_file_atomic(sc.string(), sidecar.dump(2) + "\n");
  spdlog::info("train decoder: wrote '{}' and '{}' (final loss {})", o.out, sc.string(),
               sidecar["final_metrics"]["loss"].dump());
}

}  // namespace

void add_train_decoder_command(CLI::App& app, AppState& state) {
  auto o = std::make_shared<TrainDecoderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "decoder", "Pre-train a decoder over many synthetic rooms (App. B.1 of the paper)");
  cmd->add_option("--feature", o->feature, "Which decoder: sdf")->capture_default_str();
  cmd->add_option("--out", o->out, "Weights file (sidecar: same name with .json)")
      ->capture_default_str();
  cmd->add_option("--epochs", o->epochs, "Epochs (default: config train_decoder.epochs)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", o->resume, "Continue from the checkpoint OUT.ckpt");
  cmd->callback([&state, o] { state.action = [&state, o] { run_train_decoder(state, *o); }; });
}

}  // namespace higs::cli
