#include "train/encoder/encoder_training.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/grid/grid_query.h"
#include "core/geometry/lie.h"
#include "core/base/progress.h"
#include "core/base/clock.h"
#include "slam/mapping/local_mapper.h"
#include "slam/mapping/sdf_encoder_init.h"
#include "train/common/checkpoint_file.h"

namespace higs {
namespace {


// One training room: rays, grid box and the features of the levels whose
// encoders are trained already (recomputed per step: the poses move).
struct EncoderRoom {
  uint64_t seed = 0;
  std::unique_ptr<RayBank> bank;
  GridSpec spec;
};

SdfEncoderConfig level_encoder_config(const EncoderTrainingConfig& c, const GridSpec& spec, int level) {
  SdfEncoderConfig e = c.encoder;
  e.output_dim = spec.levels[level].feature_dim;
  return e;
}

// Samples of one room for one step: encoder_rays rays under perturbed poses.
SdfSamples room_samples(const EncoderRoom& room, const EncoderTrainingConfig& c, at::Generator& gen) {
  const auto [R, t] = perturb_poses(room.bank->R_world_sensor(), room.bank->t_world_sensor(),
                                    c.pose_noise_rotation_deg * M_PI / 180.0,
                                    c.pose_noise_translation_m, gen);
  SdfFitSchedule schedule;
  schedule.sampling = c.sampling;
  schedule.min_rays_per_epoch = c.encoder_rays;
  return encoder_samples(room.bank->with_poses(R, t), schedule, gen);
}

// The level-l cost on a subset of the samples: F_{0:l-1} given, F_l = `fl`, finer zero.
SdfLossTerms level_loss(const GridSpec& spec, std::vector<torch::Tensor> features, int level,
                        const torch::Tensor& fl, SdfDecoder& decoder, const SdfSamples& s,
                        const torch::Tensor& subset, const SdfLossConfig& loss) {
  features[level] = fl;
  const std::vector<torch::Tensor> no_index(spec.num_levels());
  const auto points = s.points.index_select(0, subset);
  const auto pred = decoder->forward(grid_query(points, spec, features, no_index));
  return sdf_loss(pred, s.bound.index_select(0, subset), loss);
}

Json checkpoint_meta(const EncoderTrainingConfig& c, const GridSpec& spec, int level, int epoch,
                     const EncoderTrainingResult& res) {
  Json levels = Json::array();
  for (const auto& l : spec.levels) levels.push_back(l.to_json());
  return {{"level", level},         {"epoch", epoch},
          {"seeds", c.seeds_json()}, {"levels", levels},
          {"encoder", c.encoder.to_json()}, {"loss", res.epoch_loss},
          {"zero_init_loss", res.zero_init_loss}};
}

void save_checkpoint(const std::string& path, const Json& meta, std::vector<SdfEncoder>& encoders,
                     torch::optim::Adam& opt) {
  torch::serialize::OutputArchive ar, o;
  for (size_t l = 0; l < encoders.size(); ++l) {
    torch::serialize::OutputArchive e;
    encoders[l]->save(e);
    ar.write("encoder" + std::to_string(l), e);
  }
  opt.save(o);
  ar.write("optimizer", o);
  write_checkpoint(path, ar, meta);
}

// Restores encoders, optimiser and history after checking the settings.
void load_checkpoint(const std::string& path, const Json& expected, std::vector<SdfEncoder>& encoders,
                     torch::optim::Adam& opt, EncoderTrainingResult& res) {
  const std::string where = "checkpoint '" + path + "'";
  torch::serialize::InputArchive ar;
  const Json meta = open_checkpoint(path, "encoder-training", ar);
  for (const char* key : {"seeds", "levels", "encoder"}) {
    if (meta.at(key) != expected.at(key)) {
      throw Error(where + " was made with " + key + " " + meta.at(key).dump() +
                  ", the config asks for " + expected.at(key).dump());
    }
  }
  try {
    for (size_t l = 0; l < encoders.size(); ++l) {
      torch::serialize::InputArchive e;
      ar.read("encoder" + std::to_string(l), e);
      encoders[l]->load(e);
    }
    torch::serialize::InputArchive o;
    ar.read("optimizer", o);
    opt.load(o);
  } catch (const c10::Error& e) {
    throw Error(where + ": does not match the configured encoders (" + e.what_without_backtrace() + ")");
  }
  res.epoch_loss = meta.at("loss").get<std::vector<std::vector<double>>>();
  for (size_t l = 0; l < res.zero_init_loss.size() && l < meta.at("zero_init_loss").size(); ++l) {
    const Json& z = meta.at("zero_init_loss")[l];
    res.zero_init_loss[l] = z.is_number() ? z.get<double>() : std::nan("");
  }
}

}  // namespace

std::pair<torch::Tensor, torch::Tensor> perturb_poses(const torch::Tensor& R, const torch::Tensor& t,
                                                      double rotation_rad, double translation_m,
                                                      at::Generator gen) {
  const int64_t n = R.size(0);
  const auto w = torch::randn({n, 3}, gen, torch::kFloat32) * float(rotation_rad);
  const auto v = torch::randn({n, 3}, gen, torch::kFloat32) * float(translation_m);
  return {torch::matmul(so3_exp(w), R), t + v};
}

EncoderTrainingResult train_sdf_encoders(const EncoderTrainingConfig& c, SdfDecoder decoder,
                                         const std::string& checkpoint_path, bool resume) {
  c.validate("train_encoder");
  EncoderTrainingResult res;
  auto t0 = Clock::now();
  std::vector<EncoderRoom> rooms;
  for (TrainingRoom& r : render_training_rooms(c, c.sampling, "encoder training")) {
    EncoderRoom room;
    room.seed = r.seed;
    room.bank = std::move(r.bank);
    room.spec = build_grid_spec(room.bank->surface_points(c.grid.max_points, room.seed), c.grid);
    rooms.push_back(std::move(room));
  }
  res.data_time_s = seconds_since(t0);
  const GridSpec& spec0 = rooms[0].spec;
  if (decoder->config().input_dim != spec0.total_feature_dim()) {
    throw Error("encoder training: the decoder takes " + std::to_string(decoder->config().input_dim) +
                " features, the grid levels give " + std::to_string(spec0.total_feature_dim()));
  }
  decoder->eval();
  for (auto& p : decoder->parameters()) p.set_requires_grad(false);

  const int levels = spec0.num_levels();
  torch::manual_seed(c.seed);
  for (int l = 0; l < levels; ++l) res.encoders.push_back(SdfEncoder(level_encoder_config(c, spec0, l)));
  res.epoch_loss.assign(levels, {});
  res.zero_init_loss.assign(levels, std::nan(""));

  int start_level = 0, start_epoch = 0;
  std::unique_ptr<torch::optim::Adam> opt;
  const auto make_opt = [&](int l) {
    opt = std::make_unique<torch::optim::Adam>(res.encoders[l]->parameters(),
                                               torch::optim::AdamOptions(c.learning_rate));
  };
  make_opt(0);
  const Json expected = checkpoint_meta(c, spec0, 0, 0, res);
  if (resume) {
    // The optimiser saved is the one of the level in progress: build it first.
    torch::serialize::InputArchive probe;
    const Json meta = open_checkpoint(checkpoint_path, "encoder-training", probe);
    start_level = meta.at("level").get<int>();
    start_epoch = meta.at("epoch").get<int>();
    if (start_level < 0 || start_level > levels) {
      throw Error("checkpoint '" + checkpoint_path + "' is at level " + std::to_string(start_level));
    }
    make_opt(std::min(start_level, levels - 1));
    load_checkpoint(checkpoint_path, expected, res.encoders, *opt, res);
    res.resumed_level = start_level;
    res.resumed_epoch = start_epoch;
    spdlog::info("train encoder: resumed from '{}' at level {} epoch {}", checkpoint_path,
                 start_level, start_epoch);
  }

  t0 = Clock::now();
  Progress progress("train encoders", int64_t(levels) * c.epochs_per_level -
                                          int64_t(start_level) * c.epochs_per_level - start_epoch);
  for (int level = start_level; level < levels; ++level) {
    if (!(resume && level == start_level)) make_opt(level);
    for (int l = 0; l < levels; ++l) {
      res.encoders[l]->train(l == level);
      for (auto& p : res.encoders[l]->parameters()) p.set_requires_grad(l == level);
    }
    for (int epoch = level == start_level ? start_epoch : 0; epoch < c.epochs_per_level; ++epoch) {
      // Per-(level, epoch) generator: a resumed run draws what an unbroken one would.
      auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed * 1000003ULL + uint64_t(level) * 100003ULL +
                                                          uint64_t(epoch));
      const auto order = torch::randperm(int64_t(rooms.size()), gen, torch::kInt64);
      auto sum = torch::zeros({}, torch::kFloat64), sum_zero = torch::zeros({}, torch::kFloat64);
      for (int64_t k = 0; k < order.size(0); ++k) {
        const EncoderRoom& room = rooms[size_t(order[k].item<int64_t>())];
        const SdfSamples s = room_samples(room, c, gen);
        const int64_t m = s.points.size(0);
        const auto subset = m <= c.loss_samples ? torch::arange(m)
                                                : torch::randperm(m, gen, torch::kInt64).slice(0, 0, c.loss_samples);
        // Coarser levels from their (frozen) encoders, then this level's prediction.
        std::vector<torch::Tensor> f = zero_level_features(room.spec);
        {
          torch::NoGradGuard no_grad;
          for (int l = 0; l < level; ++l) {
            f[l] = encode_sdf_level(l, room.spec, f, decoder, res.encoders[l], s, c.loss);
          }
        }
        const auto fl = encode_sdf_level(level, room.spec, f, decoder, res.encoders[level], s, c.loss);
        const SdfLossTerms loss = level_loss(room.spec, f, level, fl, decoder, s, subset, c.loss);
        opt->zero_grad();
        loss.total.backward();
        opt->step();
        sum += loss.total.detach();
        if (epoch == 0) {
          torch::NoGradGuard no_grad;
          sum_zero += level_loss(room.spec, f, level, torch::zeros_like(fl), decoder, s, subset, c.loss).total;
        }
      }
      const double n = double(rooms.size());
      res.epoch_loss[level].push_back(sum.item<double>() / n);
      if (epoch == 0) res.zero_init_loss[level] = sum_zero.item<double>() / n;
      char note[96];
      std::snprintf(note, sizeof(note), "level %d epoch %d loss %.4f (zero init %.4f)", level, epoch + 1,
                    res.epoch_loss[level].back(), res.zero_init_loss[level]);
      progress.set_note(note);
      progress.advance();
      const bool last = epoch + 1 == c.epochs_per_level;
      if (!checkpoint_path.empty() &&
          (last || (c.checkpoint_every > 0 && (epoch + 1) % c.checkpoint_every == 0))) {
        // At the end of a level the checkpoint points at the next one (level
        // == levels: all done) with that level's fresh optimiser.
        const int next_level = last ? level + 1 : level;
        if (last && next_level < levels) make_opt(next_level);
        save_checkpoint(checkpoint_path, checkpoint_meta(c, spec0, next_level, last ? 0 : epoch + 1, res),
                        res.encoders, *opt);
      }
    }
  }
  progress.finish();
  res.train_time_s = seconds_since(t0);
  for (auto& e : res.encoders) {
    e->eval();
    for (auto& p : e->parameters()) p.set_requires_grad(false);
  }
  return res;
}

}  // namespace higs
