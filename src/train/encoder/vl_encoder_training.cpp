#include "train/encoder/vl_encoder_training.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>
#include <torch/optim/adam.h>

#include <cmath>
#include <cstdio>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/grid/grid_query.h"
#include "slam/semantics/vl_encoder_init.h"
#include "slam/semantics/vl_loss.h"
#include "train/common/checkpoint_file.h"
#include "train/common/vl_training_rooms.h"

namespace higs {
namespace {

Json vle_checkpoint_meta(int epoch, const VlEncoderTrainingConfig& c, const VlEncoderTrainingResult& r) {
  return {{"epoch", epoch}, {"seeds", c.seeds_json()}, {"encoder", c.encoder.to_json()}, {"loss", r.epoch_loss}};
}

void vle_save(const std::string& path, int epoch, std::vector<VlEncoder>& enc, torch::optim::Adam& opt,
              const VlEncoderTrainingConfig& c, const VlEncoderTrainingResult& r) {
  torch::serialize::OutputArchive ar, o;
  for (size_t l = 0; l < enc.size(); ++l) {
    torch::serialize::OutputArchive e;
    enc[l]->save(e);
    ar.write("encoder" + std::to_string(l), e);
  }
  opt.save(o);
  ar.write("optimizer", o);
  write_checkpoint(path, ar, vle_checkpoint_meta(epoch, c, r));
}

int vle_load(const std::string& path, std::vector<VlEncoder>& enc, torch::optim::Adam& opt,
             const VlEncoderTrainingConfig& c, VlEncoderTrainingResult& r) {
  const std::string where = "checkpoint '" + path + "'";
  torch::serialize::InputArchive ar;
  const Json meta = open_checkpoint(path, "VL-encoder-training", ar);
  require_checkpoint_meta(meta, "seeds", c.seeds_json(), "room seeds", where);
  require_checkpoint_meta(meta, "encoder", c.encoder.to_json(), "VL encoder", where);
  try {
    for (size_t l = 0; l < enc.size(); ++l) {
      torch::serialize::InputArchive e;
      ar.read("encoder" + std::to_string(l), e);
      enc[l]->load(e);
    }
    torch::serialize::InputArchive o;
    ar.read("optimizer", o);
    opt.load(o);
  } catch (const c10::Error& e) {
    throw Error(where + ": unreadable (" + e.what_without_backtrace() + ")");
  }
  r.epoch_loss = meta.at("loss").get<std::vector<double>>();
  return meta.at("epoch").get<int>();
}

// Mean cosine similarity at every room's held-out points: encoded (both
// levels, from all mapping points) and with zero features.
std::pair<double, double> vle_held_out(std::vector<VlTrainingRoom>& rooms, VlDecoder& decoder,
                                       std::vector<VlEncoder>& enc) {
  torch::NoGradGuard no_grad;
  for (auto& e : enc) e->eval();
  double s_enc = 0, s_zero = 0;
  int64_t n = 0;
  for (auto& r : rooms) {
    const auto& hp = r.bank->held_out_points();
    if (hp.size(0) == 0) continue;
    const VlEncoding e = encode_vl_levels(r.grid, decoder, enc, r.bank->points(), r.bank->targets());
    std::vector<torch::Tensor> index, zeros;
    for (int l = 0; l < r.grid->num_levels(); ++l) {
      index.push_back(r.grid->level_index(l));
      zeros.push_back(torch::zeros_like(e.features[size_t(l)]));
    }
    const auto y = r.bank->held_out_targets();
    s_enc += cosine_similarity_rows(decoder->forward(grid_query(hp, r.grid->spec(), e.features, index)), y).sum().item<double>();
    s_zero += cosine_similarity_rows(decoder->forward(grid_query(hp, r.grid->spec(), zeros, index)), y).sum().item<double>();
    n += hp.size(0);
  }
  for (auto& e : enc) e->train();
  return {n ? s_enc / double(n) : std::nan(""), n ? s_zero / double(n) : std::nan("")};
}

}  // namespace

VlEncoderTrainingConfig::VlEncoderTrainingConfig() {
  first_seed = 2000;
  num_scenes = 32;
  frames_per_scene = 16;
}

VlEncoderTrainingConfig VlEncoderTrainingConfig::from_json(const Json& j, const std::string& path) {
  VlEncoderTrainingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("epochs", c.epochs);
  r.get("learning_rate", c.learning_rate);
  r.get("level_weights", c.level_weights);
  r.get("points_per_room", c.points_per_room);
  r.get("checkpoint_every", c.checkpoint_every);
  r.get("seed", c.seed);
  r.get("holdout_fraction", c.holdout_fraction);
  r.get("allocation_distance_m", c.allocation_distance_m);
  r.section("encoder", c.encoder);
  r.section("lifting", c.lifting);
  r.section("grid", c.grid);
  r.finish();
  c.validate(path);
  return c;
}

Json VlEncoderTrainingConfig::to_json() const {
  Json j = {{"epochs", epochs},
            {"learning_rate", learning_rate},
            {"level_weights", level_weights},
            {"points_per_room", points_per_room},
            {"checkpoint_every", checkpoint_every},
            {"seed", seed},
            {"holdout_fraction", holdout_fraction},
            {"allocation_distance_m", allocation_distance_m},
            {"encoder", encoder.to_json()},
            {"lifting", lifting.to_json()},
            {"grid", grid.to_json()}};
  write(j);
  return j;
}

void VlEncoderTrainingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  TrainingRoomsConfig::validate(path);
  config_require(epochs >= 0, p + "epochs", "must be >= 0", epochs);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate", "must be > 0", learning_rate);
  config_require(level_weights.size() == grid.levels.size(), p + "level_weights", "needs one weight per grid level",
                 level_weights);
  config_require(points_per_room > 1, p + "points_per_room", "must be > 1 (BatchNorm)", points_per_room);
  config_require(checkpoint_every >= 0, p + "checkpoint_every", "must be >= 0", checkpoint_every);
  config_require(holdout_fraction >= 0 && holdout_fraction < 1, p + "holdout_fraction", "must be in [0, 1)",
                 holdout_fraction);
  encoder.validate(p + "encoder");
  lifting.validate(p + "lifting");
  grid.validate(p + "grid");
  for (const auto& l : grid.levels) {
    config_require(l.sparse && l.feature_dim == encoder.output_dim, p + "grid.levels",
                   "must be sparse with encoder.output_dim features", l.to_json());
  }
}

VlEncoderTrainingResult train_vl_encoders(const VlEncoderTrainingConfig& c, VlDecoder decoder,
                                          const std::string& checkpoint_path, bool resume) {
  c.validate("train_vl_encoder");
  VlEncoderTrainingResult res;
  decoder->eval();
  for (auto& p : decoder->parameters()) p.set_requires_grad(false);
  torch::manual_seed(c.seed);
  std::vector<VlEncoder> enc;
  std::vector<torch::Tensor> params;
  for (size_t l = 0; l < c.grid.levels.size(); ++l) {
    enc.emplace_back(c.encoder);
    enc.back()->train();
    for (auto& p : enc.back()->parameters()) params.push_back(p);
  }
  torch::optim::Adam opt(params, torch::optim::AdamOptions(c.learning_rate));
  int start = 0;
  if (resume) {
    start = vle_load(checkpoint_path, enc, opt, c, res);
    res.resumed_from_epoch = start;
    spdlog::info("train VL encoders: resumed from '{}' at epoch {}", checkpoint_path, start);
  }
  auto t0 = Clock::now();
  VlRoomSettings settings;
  settings.lifting = c.lifting;
  settings.grid = c.grid;
  settings.allocation_distance_m = c.allocation_distance_m;
  settings.holdout_fraction = c.holdout_fraction;
  settings.seed = c.seed;
  std::vector<VlTrainingRoom> rooms = render_vl_training_rooms(c, c.seeds(), settings, "VL encoder training");
  res.data_time_s = seconds_since(t0);

  t0 = Clock::now();
  auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed + 3);
  const int64_t nr = int64_t(rooms.size());
  Progress progress("VL encoders", int64_t(c.epochs - start) * nr);
  for (int epoch = start; epoch < c.epochs; ++epoch) {
    const auto order = torch::randperm(nr, gen, torch::kInt64);
    auto sum = torch::zeros({}, torch::kFloat64);
    for (int64_t k = 0; k < nr; ++k) {
      auto& r = rooms[size_t(order[k].item<int64_t>())];
      const int64_t frames = r.bank->num_frames();
      const VlSamples s = r.bank->sample(torch::arange(frames, torch::kInt64), (c.points_per_room + frames - 1) / frames, gen);
      if (s.points.size(0) < 2) continue;
      opt.zero_grad();
      const VlEncoding e = encode_vl_levels(r.grid, decoder, enc, s.points, s.targets);
      torch::Tensor loss = c.level_weights[0] * e.costs[0];
      for (size_t l = 1; l < e.costs.size(); ++l) loss = loss + c.level_weights[l] * e.costs[l];
      loss.backward();
      opt.step();
      sum += loss.detach();
      progress.advance();
    }
    res.epoch_loss.push_back(sum.item<double>() / double(nr));
    char note[64];
    std::snprintf(note, sizeof(note), "epoch %d cost %.4f", epoch + 1, res.epoch_loss.back());
    progress.set_note(note);
    res.epochs_done = epoch + 1;
    const bool last = epoch + 1 == c.epochs;
    if (!checkpoint_path.empty() && (last || (c.checkpoint_every > 0 && (epoch + 1) % c.checkpoint_every == 0))) {
      vle_save(checkpoint_path, epoch + 1, enc, opt, c, res);
    }
  }
  progress.finish();
  res.epochs_done = std::max(res.epochs_done, start);
  std::tie(res.held_out_cos, res.zero_cos) = vle_held_out(rooms, decoder, enc);
  res.train_time_s = seconds_since(t0);
  for (auto& e : enc) {
    e->eval();
    for (auto& p : e->parameters()) p.set_requires_grad(false);
  }
  res.encoders = enc;
  spdlog::info("train VL encoders: held-out cos-sim {:.4f} (zero features {:.4f})", res.held_out_cos, res.zero_cos);
  return res;
}

}  // namespace higs
