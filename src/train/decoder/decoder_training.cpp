#include "train/decoder/decoder_training.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/progress.h"
#include "core/base/clock.h"
#include "slam/mapping/local_mapper.h"
#include "slam/sdf/ray_bank.h"
#include "train/common/checkpoint_file.h"

namespace higs {
namespace {


// One training room: its rays and its own grid with an optimiser.
struct DecoderRoom {
  uint64_t seed = 0;
  std::unique_ptr<RayBank> bank;
  HierarchicalGrid grid{nullptr};
  std::unique_ptr<torch::optim::Adam> opt;
};

DecoderRoom make_room(TrainingRoom&& room, const DecoderTrainingConfig& c) {
  DecoderRoom r;
  r.seed = room.seed;
  r.bank = std::move(room.bank);
  const uint64_t seed = r.seed;
  const GridSpec spec = build_grid_spec(r.bank->surface_points(c.grid.max_points, seed), c.grid);
  torch::manual_seed(c.seed * 7919 + seed);
  r.grid = HierarchicalGrid(spec, c.init);
  r.opt = std::make_unique<torch::optim::Adam>(r.grid->parameters(),
                                               torch::optim::AdamOptions(c.feature_learning_rate));
  return r;
}


void save_checkpoint(const std::string& path, int epoch, SdfDecoder& decoder,
                     torch::optim::Adam& dec_opt, std::vector<DecoderRoom>& rooms,
                     const DecoderTrainingResult& res, const DecoderTrainingConfig& c) {
  torch::serialize::OutputArchive ar;
  torch::serialize::OutputArchive dec, dopt;
  decoder->save(dec);
  dec_opt.save(dopt);
  ar.write("decoder", dec);
  ar.write("decoder_optimizer", dopt);
  for (size_t i = 0; i < rooms.size(); ++i) {
    torch::serialize::OutputArchive g, o;
    rooms[i].grid->save(g);
    rooms[i].opt->save(o);
    ar.write("grid" + std::to_string(i), g);
    ar.write("grid_optimizer" + std::to_string(i), o);
  }
  Json meta = {{"epoch", epoch},
               {"seeds", c.seeds_json()},
               {"decoder", c.decoder.to_json()},
               {"loss", res.epoch_loss},
               {"near_surface", res.epoch_near_surface},
               {"free_space", res.epoch_free_space}};
  write_checkpoint(path, ar, meta);
}

int load_checkpoint(const std::string& path, SdfDecoder& decoder, torch::optim::Adam& dec_opt,
                    std::vector<DecoderRoom>& rooms, DecoderTrainingResult& res,
                    const DecoderTrainingConfig& c) {
  const std::string where = "checkpoint '" + path + "'";
  torch::serialize::InputArchive ar;
  const Json meta = open_checkpoint(path, "decoder-training", ar);
  require_checkpoint_meta(meta, "seeds", c.seeds_json(), "room seeds", where);
  require_checkpoint_meta(meta, "decoder", c.decoder.to_json(), "decoder", where);
  try {
    torch::serialize::InputArchive dec, dopt;
    ar.read("decoder", dec);
    decoder->load(dec);
    ar.read("decoder_optimizer", dopt);
    dec_opt.load(dopt);
    for (size_t i = 0; i < rooms.size(); ++i) {
      torch::serialize::InputArchive g, o;
      ar.read("grid" + std::to_string(i), g);
      rooms[i].grid->load(g);
      ar.read("grid_optimizer" + std::to_string(i), o);
      rooms[i].opt->load(o);
    }
  } catch (const c10::Error& e) {
    throw Error(where + ": does not match the configured rooms (" + e.what_without_backtrace() + ")");
  }
  res.epoch_loss = meta.at("loss").get<std::vector<double>>();
  res.epoch_near_surface = meta.at("near_surface").get<std::vector<double>>();
  res.epoch_free_space = meta.at("free_space").get<std::vector<double>>();
  return meta.at("epoch").get<int>();
}

}  // namespace

DecoderTrainingResult train_sdf_decoder(const DecoderTrainingConfig& c,
                                        const std::string& checkpoint_path, bool resume) {
  c.validate("train_decoder");
  DecoderTrainingResult res;
  auto t0 = Clock::now();
  std::vector<DecoderRoom> rooms;
  for (TrainingRoom& room : render_training_rooms(c, c.sampling, "decoder training")) {
    rooms.push_back(make_room(std::move(room), c));
  }
  res.data_time_s = seconds_since(t0);

  torch::manual_seed(c.seed);
  SdfDecoder decoder(c.decoder);
  if (decoder->config().input_dim != rooms[0].grid->spec().total_feature_dim()) {
    throw Error("decoder training: decoder.input_dim " + std::to_string(c.decoder.input_dim) +
                " does not match the grid levels' " +
                std::to_string(rooms[0].grid->spec().total_feature_dim()) + " features");
  }
  torch::optim::Adam dec_opt(decoder->parameters(),
                             torch::optim::AdamOptions(c.decoder_learning_rate));
  int start_epoch = 0;
  if (resume) {
    start_epoch = load_checkpoint(checkpoint_path, decoder, dec_opt, rooms, res, c);
    res.resumed_from_epoch = start_epoch;
    spdlog::info("train decoder: resumed from '{}' at epoch {}", checkpoint_path, start_epoch);
  }

  t0 = Clock::now();
  // The (room, frame batch) steps of one epoch.
  std::vector<std::pair<int, torch::Tensor>> steps;
  const int num_levels = rooms[0].grid->num_levels();
  Progress progress("train decoder", int64_t(c.epochs - start_epoch));
  for (int epoch = start_epoch; epoch < c.epochs; ++epoch) {
    // Per-epoch generator: a resumed run draws the same rays as an unbroken one.
    auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed * 1000003ULL + uint64_t(epoch));
    const bool coarse_only = epoch < c.coarse_only_epochs;
    steps.clear();
    for (size_t i = 0; i < rooms.size(); ++i) {
      for (int l = 1; l < num_levels; ++l) rooms[i].grid->set_level_enabled(l, !coarse_only);
      const auto frames = rooms[i].bank->frames_with_rays();
      const auto order = frames.index_select(0, torch::randperm(frames.size(0), gen, torch::kInt64));
      for (int64_t b = 0; b < order.size(0); b += c.frames_per_batch) {
        steps.emplace_back(int(i), order.slice(0, b, std::min<int64_t>(order.size(0), b + c.frames_per_batch)));
      }
    }
    const auto step_order = torch::randperm(int64_t(steps.size()), gen, torch::kInt64);
    const auto* so = step_order.data_ptr<int64_t>();
    auto sum_total = torch::zeros({}, torch::kFloat64);
    auto sum_near = torch::zeros({}, torch::kFloat64);
    auto sum_free = torch::zeros({}, torch::kFloat64);
    for (size_t k = 0; k < steps.size(); ++k) {
      DecoderRoom& room = rooms[size_t(steps[size_t(so[k])].first)];
      const SdfSamples s = sample_sdf_rays(*room.bank, steps[size_t(so[k])].second, c.sampling, gen);
      dec_opt.zero_grad();
      room.opt->zero_grad();
      const SdfLossTerms loss = sdf_samples_loss(room.grid, decoder, s, c.loss);
      loss.total.backward();
      dec_opt.step();
      room.opt->step();
      sum_total += loss.total.detach();
      sum_near += loss.near_surface.detach();
      sum_free += loss.free_space.detach();
    }
    const double n = double(std::max<size_t>(steps.size(), 1));
    res.epoch_loss.push_back(sum_total.item<double>() / n);
    res.epoch_near_surface.push_back(sum_near.item<double>() / n);
    res.epoch_free_space.push_back(sum_free.item<double>() / n);
    res.epochs_done = epoch + 1;
    char note[96];
    std::snprintf(note, sizeof(note), "epoch %d loss %.4f%s", epoch + 1, res.epoch_loss.back(),
                  coarse_only ? " (coarse)" : "");
    progress.set_note(note);
    progress.advance();
    const bool last = epoch + 1 == c.epochs;
    if (!checkpoint_path.empty() &&
        (last || (c.checkpoint_every > 0 && (epoch + 1) % c.checkpoint_every == 0))) {
      save_checkpoint(checkpoint_path, epoch + 1, decoder, dec_opt, rooms, res, c);
    }
  }
  progress.finish();
  res.epochs_done = std::max(res.epochs_done, start_epoch);
  res.train_time_s = seconds_since(t0);
  decoder->eval();
  res.decoder = decoder;
  return res;
}

}  // namespace higs
