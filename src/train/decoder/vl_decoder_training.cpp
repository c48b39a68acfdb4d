#include "train/decoder/vl_decoder_training.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>
#include <torch/nn/functional/loss.h>
#include <torch/optim/adam.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/base/unit_rows.h"
#include "slam/semantics/feature_bank.h"
#include "slam/semantics/vl_loss.h"
#include "slam/semantics/vl_mapping.h"
#include "train/common/checkpoint_file.h"
#include "train/common/vl_training_rooms.h"

namespace higs {
namespace {

// Points per room that enter the contrastive term (a strided subset).
constexpr int64_t kContrastivePoints = 512;

// The contrastive term's inputs of one step, gathered room by room: decoded
// features, the distinct target features of every room (one class each) and
// each point's own class.
struct ContrastiveBatch {
  std::vector<torch::Tensor> pred, classes, own;
  int64_t num_classes = 0;

  void add(const torch::Tensor& room_pred, const torch::Tensor& table, const torch::Tensor& rows) {
    const auto [distinct, own_class, counts] = at::_unique2(rows, /*sorted=*/true, /*return_inverse=*/true);
    (void)counts;
    const int64_t stride = std::max<int64_t>(1, (room_pred.size(0) + kContrastivePoints - 1) / kContrastivePoints);
    const auto pick = torch::arange(0, room_pred.size(0), stride, torch::kInt64);
    pred.push_back(room_pred.index_select(0, pick));
    own.push_back(own_class.index_select(0, pick) + num_classes);
    classes.push_back(table.index_select(0, distinct));
    num_classes += distinct.size(0);
  }
  // InfoNCE: logits = cos(pred_i, class_j) / temperature over every class of
  // the step (other rooms' targets included), the point's own target the label.
  torch::Tensor cost(double temperature) const {
    const auto logits = unit_rows(torch::cat(pred)).matmul(unit_rows(torch::cat(classes)).t()) / temperature;
    return torch::nn::functional::cross_entropy(logits, torch::cat(own));
  }
};

std::vector<VlTrainingRoom> vlt_render_rooms(const VlDecoderTrainingConfig& c, const std::vector<uint64_t>& seeds) {
  VlRoomSettings settings;
  settings.lifting = c.lifting;
  settings.grid = c.grid;
  settings.allocation_distance_m = c.allocation_distance_m;
  settings.init = c.init;
  settings.holdout_fraction = c.holdout_fraction;
  settings.seed = c.seed;
  return render_vl_training_rooms(c, seeds, settings, "VL decoder training");
}

// JSON has no NaN: NaN entries go out as null and come back as NaN.
Json vlt_json_numbers(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(finite_or_null(x));
  return a;
}

std::vector<double> vlt_read_numbers(const Json& a, const std::string& where) {
  if (!a.is_array()) throw Error(where + ": history is not an array");
  std::vector<double> v;
  for (const auto& x : a) v.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return v;
}

void vlt_save_checkpoint(const std::string& path, int chunks_done, VlDecoder& decoder, torch::optim::Adam& opt,
                         const VlDecoderTrainingResult& res, const VlDecoderTrainingConfig& c) {
  torch::serialize::OutputArchive ar, dec, dopt;
  decoder->save(dec);
  opt.save(dopt);
  ar.write("decoder", dec);
  ar.write("decoder_optimizer", dopt);
  const Json meta = {{"chunks_done", chunks_done},         {"seeds", c.seeds_json()},
                     {"decoder", c.decoder.to_json()},     {"chunk_loss", vlt_json_numbers(res.chunk_loss)},
                     {"chunk_held_out_cos", vlt_json_numbers(res.chunk_held_out_cos)}};
  write_checkpoint(path, ar, meta);
}

int vlt_load_checkpoint(const std::string& path, VlDecoder& decoder, torch::optim::Adam& opt,
                        VlDecoderTrainingResult& res, const VlDecoderTrainingConfig& c) {
  const std::string where = "checkpoint '" + path + "'";
  torch::serialize::InputArchive ar;
  const Json meta = open_checkpoint(path, "VL-decoder-training", ar);
  require_checkpoint_meta(meta, "seeds", c.seeds_json(), "room seeds", where);
  require_checkpoint_meta(meta, "decoder", c.decoder.to_json(), "VL decoder", where);
  try {
    torch::serialize::InputArchive dec, dopt;
    ar.read("decoder", dec);
    decoder->load(dec);
    ar.read("decoder_optimizer", dopt);
    opt.load(dopt);
  } catch (const c10::Error& e) {
    throw Error(where + ": unreadable (" + e.what_without_backtrace() + ")");
  }
  res.chunk_loss = vlt_read_numbers(meta.value("chunk_loss", Json()), where);
  res.chunk_held_out_cos = vlt_read_numbers(meta.value("chunk_held_out_cos", Json()), where);
  if (!meta.contains("chunks_done") || !meta.at("chunks_done").is_number_integer()) {
    throw Error(where + ": no chunk count");
  }
  return meta.at("chunks_done").get<int>();
}

// Mean cosine similarity of the decoded grids at every room's held-out points.
double vlt_held_out_cos(std::vector<VlTrainingRoom>& rooms, VlDecoder& decoder) {
  torch::NoGradGuard no_grad;
  double sum = 0;
  int64_t n = 0;
  for (auto& r : rooms) {
    const auto& p = r.bank->held_out_points();
    if (p.size(0) == 0) continue;
    const auto cs = cosine_similarity_rows(decoder->forward(r.grid->query(p)), r.bank->held_out_targets());
    sum += cs.sum().item<double>();
    n += cs.size(0);
  }
  return n > 0 ? sum / double(n) : std::nan("");
}

}  // namespace

VlDecoderTrainingConfig::VlDecoderTrainingConfig() {
  first_seed = 2000;
  num_scenes = 64;
  frames_per_scene = 16;
}

VlDecoderTrainingConfig VlDecoderTrainingConfig::from_json(const Json& j, const std::string& path) {
  VlDecoderTrainingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("scenes_per_chunk", c.scenes_per_chunk);
  r.get("epochs_per_chunk", c.epochs_per_chunk);
  r.get("rounds", c.rounds);
  r.get("scenes_per_batch", c.scenes_per_batch);
  r.get("points_per_scene", c.points_per_scene);
  r.get("decoder_learning_rate", c.decoder_learning_rate);
  r.get("feature_learning_rate", c.feature_learning_rate);
  r.get("holdout_fraction", c.holdout_fraction);
  r.get("contrastive_weight", c.contrastive_weight);
  r.get("contrastive_temperature", c.contrastive_temperature);
  r.get("allocation_distance_m", c.allocation_distance_m);
  r.get("seed", c.seed);
  r.section("decoder", c.decoder);
  r.section("lifting", c.lifting);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.finish();
  c.validate(path);
  return c;
}

Json VlDecoderTrainingConfig::to_json() const {
  Json j = {{"scenes_per_chunk", scenes_per_chunk},
            {"epochs_per_chunk", epochs_per_chunk},
            {"rounds", rounds},
            {"scenes_per_batch", scenes_per_batch},
            {"points_per_scene", points_per_scene},
            {"decoder_learning_rate", decoder_learning_rate},
            {"feature_learning_rate", feature_learning_rate},
            {"holdout_fraction", holdout_fraction},
            {"contrastive_weight", contrastive_weight},
            {"contrastive_temperature", contrastive_temperature},
            {"allocation_distance_m", allocation_distance_m},
            {"seed", seed},
            {"decoder", decoder.to_json()},
            {"lifting", lifting.to_json()},
            {"grid", grid.to_json()},
            {"init", init.to_json()}};
  write(j);
  return j;
}

void VlDecoderTrainingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  TrainingRoomsConfig::validate(path);
  config_require(scenes_per_chunk > 0, p + "scenes_per_chunk", "must be > 0", scenes_per_chunk);
  config_require(epochs_per_chunk >= 0, p + "epochs_per_chunk", "must be >= 0", epochs_per_chunk);
  config_require(rounds > 0, p + "rounds", "must be > 0", rounds);
  config_require(scenes_per_batch > 0, p + "scenes_per_batch", "must be > 0", scenes_per_batch);
  config_require(points_per_scene > 0, p + "points_per_scene", "must be > 0", points_per_scene);
  config_require(std::isfinite(contrastive_weight) && contrastive_weight >= 0, p + "contrastive_weight",
                 "must be >= 0", contrastive_weight);
  config_require(std::isfinite(contrastive_temperature) && contrastive_temperature > 0,
                 p + "contrastive_temperature", "must be > 0", contrastive_temperature);
  config_require(std::isfinite(decoder_learning_rate) && decoder_learning_rate > 0, p + "decoder_learning_rate",
                 "must be > 0", decoder_learning_rate);
  config_require(std::isfinite(feature_learning_rate) && feature_learning_rate > 0, p + "feature_learning_rate",
                 "must be > 0", feature_learning_rate);
  config_require(holdout_fraction >= 0 && holdout_fraction < 1, p + "holdout_fraction", "must be in [0, 1)",
                 holdout_fraction);
  config_require(std::isfinite(allocation_distance_m) && allocation_distance_m >= 0, p + "allocation_distance_m",
                 "must be >= 0", allocation_distance_m);
  decoder.validate(p + "decoder");
  lifting.validate(p + "lifting");
  grid.validate(p + "grid");
  init.validate(p + "init");
  int64_t width = 0;
  for (const auto& l : grid.levels) width += l.feature_dim;
  config_require(width == decoder.input_dim, p + "decoder.input_dim", "must equal the grid levels' feature sum",
                 decoder.input_dim);
  config_require(decoder.output_dim == synth.semantics.dim, p + "decoder.output_dim",
                 "must equal the rooms' feature width synth.semantics.dim", decoder.output_dim);
}

VlDecoderTrainingResult train_vl_decoder(const VlDecoderTrainingConfig& c, const std::string& checkpoint_path,
                                         bool resume) {
  c.validate("train_vl_decoder");
  VlDecoderTrainingResult res;
  torch::manual_seed(c.seed);
  VlDecoder decoder(c.decoder);
  decoder->train();
  torch::optim::Adam dec_opt(decoder->parameters(), torch::optim::AdamOptions(c.decoder_learning_rate));
  int start = 0;
  if (resume) {
    start = vlt_load_checkpoint(checkpoint_path, decoder, dec_opt, res, c);
    res.resumed_from_chunk = start;
    spdlog::info("train VL decoder: resumed from '{}' after chunk {}", checkpoint_path, start);
  }
  const auto seeds = c.seeds();
  const int chunks_per_round = int((seeds.size() + size_t(c.scenes_per_chunk) - 1) / size_t(c.scenes_per_chunk));
  const int total_chunks = chunks_per_round * c.rounds;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed + 1);
  for (int chunk = start; chunk < total_chunks; ++chunk) {
    const size_t first = size_t(chunk % chunks_per_round) * size_t(c.scenes_per_chunk);
    const std::vector<uint64_t> chunk_seeds(seeds.begin() + long(first),
                                            seeds.begin() + long(std::min(seeds.size(), first + size_t(c.scenes_per_chunk))));
    auto t0 = Clock::now();
    std::vector<VlTrainingRoom> rooms = vlt_render_rooms(c, chunk_seeds);
    res.data_time_s += seconds_since(t0);

    t0 = Clock::now();
    std::vector<torch::Tensor> grid_params;
    for (auto& r : rooms) {
      for (auto& p : r.grid->parameters()) grid_params.push_back(p);
    }
    torch::optim::Adam grid_opt(grid_params, torch::optim::AdamOptions(c.feature_learning_rate));
    const int64_t nr = int64_t(rooms.size());
    const int64_t batches = (nr + c.scenes_per_batch - 1) / c.scenes_per_batch;
    char label[64];
    std::snprintf(label, sizeof(label), "VL decoder chunk %d/%d", chunk + 1, total_chunks);
    Progress progress(label, int64_t(c.epochs_per_chunk) * batches);
    double last_epoch = std::nan("");
    for (int epoch = 0; epoch < c.epochs_per_chunk; ++epoch) {
      const auto order = torch::randperm(nr, gen, torch::kInt64);
      auto sum = torch::zeros({}, torch::kFloat64);
      for (int64_t b = 0; b < batches; ++b) {
        dec_opt.zero_grad();
        grid_opt.zero_grad();
        torch::Tensor loss;
        ContrastiveBatch contrastive;
        const int64_t end = std::min(nr, (b + 1) * c.scenes_per_batch);
        for (int64_t k = b * c.scenes_per_batch; k < end; ++k) {
          auto& r = rooms[size_t(order[k].item<int64_t>())];
          const int64_t frames = r.bank->num_frames();
          const int64_t per_frame = (c.points_per_scene + frames - 1) / frames;
          const VlSamples s = r.bank->sample(torch::arange(frames, torch::kInt64), per_frame, gen);
          const auto pred = decoder->forward(r.grid->query(s.points));
          const auto l = cosine_feature_loss(pred, s.targets);
          if (c.contrastive_weight > 0) contrastive.add(pred, r.bank->feature_table(), s.rows);
          loss = loss.defined() ? loss + l : l;
        }
        loss = loss / double(end - b * c.scenes_per_batch);
        if (c.contrastive_weight > 0) loss = loss + c.contrastive_weight * contrastive.cost(c.contrastive_temperature);
        loss.backward();
        dec_opt.step();
        grid_opt.step();
        sum += loss.detach();
        progress.advance();
      }
      last_epoch = sum.item<double>() / double(batches);
      char note[64];
      std::snprintf(note, sizeof(note), "epoch %d cos cost %.4f", epoch + 1, last_epoch);
      progress.set_note(note);
    }
    progress.finish();
    decoder->eval();
    res.chunk_loss.push_back(last_epoch);
    res.chunk_held_out_cos.push_back(vlt_held_out_cos(rooms, decoder));
    decoder->train();
    res.train_time_s += seconds_since(t0);
    spdlog::info("train VL decoder: chunk {}/{} ({} rooms): cost {:.4f}, held-out cos-sim {:.4f}", chunk + 1,
                 total_chunks, rooms.size(), last_epoch, res.chunk_held_out_cos.back());
    res.chunks_done = chunk + 1;
    if (!checkpoint_path.empty()) vlt_save_checkpoint(checkpoint_path, chunk + 1, decoder, dec_opt, res, c);
  }
  res.chunks_done = std::max(res.chunks_done, start);
  decoder->eval();
  for (auto& p : decoder->parameters()) p.set_requires_grad(false);
  res.decoder = decoder;
  return res;
}

}  // namespace higs
