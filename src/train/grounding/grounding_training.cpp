#include "train/grounding/grounding_training.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>
#include <torch/nn/modules/batchnorm.h>
#include <torch/nn/utils/clip_grad.h>
#include <torch/optim/adam.h>

#include <algorithm>
#include <cstdio>
#include <set>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/progress.h"
#include "core/synth/referring.h"
#include "core/synth/semantics.h"
#include "train/common/checkpoint_file.h"

namespace higs {
namespace {

GroundingTarget gt_target(const GroundingRoom& room, const torch::Tensor& kept, size_t u, const TokenBatch& batch,
                          int64_t b) {
  const synth::Utterance& utt = room.utterances[u];
  const ObjectBox& o = room.objects.at(utt.target_id);
  GroundingTarget t;
  t.boxes = torch::tensor({{float(o.min.x()), float(o.min.y()), float(o.min.z()), float(o.max.x()),
                            float(o.max.y()), float(o.max.z())}});
  t.token_mask = torch::zeros({1, batch.tokens.size(1)});
  for (int64_t p : query_target_positions(batch.words[size_t(b)], room.queries[u])) t.token_mask[0][p] = 1.0f;
  const auto it = room.vertex_masks.find(utt.target_id);
  t.vertex_mask =
      (it != room.vertex_masks.end() ? it->second.index_select(0, kept) : torch::zeros({kept.size(0)})).unsqueeze(0);
  return t;
}


std::vector<torch::nn::BatchNorm1dImpl*> batch_norms(GroundingNet& net) {
  std::vector<torch::nn::BatchNorm1dImpl*> out;
  for (const auto& m : net->modules(false)) {
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm1dImpl*>(m.get())) out.push_back(bn);
  }
  return out;
}

// BatchNorm statistics for averaged weights (SWA): a cumulative average of
// the batch statistics of one pass over the training scenes.
void recompute_batch_norm(GroundingNet& net, const std::vector<GroundingRoom>& rooms, const std::vector<size_t>& train) {
  auto norms = batch_norms(net);
  if (norms.empty() || train.empty()) return;
  std::vector<c10::optional<double>> momentum;
  for (auto* bn : norms) {
    momentum.push_back(bn->options.momentum());
    bn->reset_running_stats();
    bn->options.momentum(c10::nullopt);
  }
  torch::NoGradGuard no_grad;
  net->train();
  for (size_t r : train) net->encode_scene(net->input_scene(rooms[r].scene));
  for (size_t k = 0; k < norms.size(); ++k) norms[k]->options.momentum(momentum[k]);
}

std::vector<torch::Tensor> running_buffers(GroundingNet& net) {
  std::vector<torch::Tensor> out;
  for (auto* bn : batch_norms(net)) {
    out.push_back(bn->running_mean);
    out.push_back(bn->running_var);
  }
  return out;
}

Json gt_meta(int epoch, int swa_count, const GroundingTrainingConfig& c, const GroundingNetConfig& net,
             const GroundingTrainingResult& r) {
  Json history = Json::array();
  for (const auto& e : r.history) history.push_back(e.to_json());
  return {{"epoch", epoch}, {"swa_count", swa_count}, {"seeds", c.seeds_json()}, {"net", net.to_json()},
          {"loss", c.loss.to_json()}, {"history", history}};
}

void gt_save(const std::string& path, int epoch, GroundingNet& net, torch::optim::Adam& opt,
             const std::vector<torch::Tensor>& swa, int swa_count, const GroundingTrainingConfig& c,
             const GroundingTrainingResult& r) {
  torch::serialize::OutputArchive ar, n, o;
  net->save(n);
  ar.write("net", n);
  opt.save(o);
  ar.write("optimizer", o);
  for (size_t k = 0; k < swa.size(); ++k) ar.write("swa" + std::to_string(k), swa[k]);
  write_checkpoint(path, ar, gt_meta(epoch, swa_count, c, net->config(), r));
}

int gt_load(const std::string& path, GroundingNet& net, torch::optim::Adam& opt, std::vector<torch::Tensor>& swa,
            int& swa_count, const GroundingTrainingConfig& c, GroundingTrainingResult& r) {
  const std::string where = "checkpoint '" + path + "'";
  torch::serialize::InputArchive ar;
  const Json meta = open_checkpoint(path, "grounding-training", ar);
  require_checkpoint_meta(meta, "seeds", c.seeds_json(), "room seeds", where);
  // answer_box only picks the box at inference; checkpoints written before it existed resume.
  Json saved = meta;
  Json now = net->config().to_json();
  saved["net"].erase("answer_box");
  now.erase("answer_box");
  require_checkpoint_meta(saved, "net", now, "network config (sizes and vocabulary)", where);
  require_checkpoint_meta(meta, "loss", c.loss.to_json(), "loss config", where);
  try {
    torch::serialize::InputArchive n, o;
    ar.read("net", n);
    net->load(n);
    ar.read("optimizer", o);
    opt.load(o);
    for (size_t k = 0; k < swa.size(); ++k) ar.read("swa" + std::to_string(k), swa[k]);
  } catch (const c10::Error& e) {
    throw Error(where + ": unreadable (" + e.what_without_backtrace() + ")");
  }
  swa_count = meta.at("swa_count").get<int>();
  for (const auto& e : meta.at("history")) {
    GroundingTrainingResult::Epoch h;
    h.total = e.at("total").get<double>();
    h.token = e.at("token").get<double>();
    h.l1 = e.at("l1").get<double>();
    h.giou = e.at("giou").get<double>();
    h.mask_bce = e.at("mask_bce").get<double>();
    h.mask_dice = e.at("mask_dice").get<double>();
    h.selection = e.value("selection", 0.0);
    r.history.push_back(h);
  }
  return meta.at("epoch").get<int>();
}

}  // namespace

std::vector<bool> targets_seen(const GroundingRoom& room) {
  std::vector<bool> seen;
  for (const auto& u : room.utterances) {
    const auto it = room.vertex_masks.find(u.target_id);
    seen.push_back(it != room.vertex_masks.end() && it->second.sum().item<double>() > 0);
  }
  return seen;
}

GroundingItems epoch_items(const std::vector<GroundingRoom>& rooms, const std::vector<size_t>& train, int per_item,
                           int per_room, uint64_t seed, int epoch, const std::vector<std::vector<bool>>& usable) {
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed * 1000003ull + uint64_t(epoch) + 1);
  GroundingItems items;
  for (size_t r : train) {
    const int64_t all = int64_t(rooms[r].utterances.size());
    const torch::Tensor order = torch::randperm(all, gen, torch::kInt64);
    std::vector<size_t> kept;
    for (int64_t k = 0; k < all && (per_room <= 0 || int64_t(kept.size()) < per_room); ++k) {
      const size_t u = size_t(order[k].item<int64_t>());
      if (usable.empty() || usable[r][u]) kept.push_back(u);
    }
    for (size_t start = 0; start < kept.size(); start += size_t(per_item)) {
      items.emplace_back(r, std::vector<size_t>(kept.begin() + long(start),
                                                kept.begin() + long(std::min(kept.size(), start + size_t(per_item)))));
    }
  }
  const torch::Tensor order = torch::randperm(int64_t(items.size()), gen, torch::kInt64);
  GroundingItems shuffled;
  for (int64_t k = 0; k < order.size(0); ++k) shuffled.push_back(items[size_t(order[k].item<int64_t>())]);
  return shuffled;
}

double grounding_training_step(GroundingNet& net, torch::optim::Optimizer& optimizer,
                               const std::vector<GroundingRoom>& rooms, const GroundingItems& items,
                               const GroundingTrainingConfig& config, const DistributedContext& engine,
                               uint64_t step_seed, GroundingLossTerms* terms) {
  TORCH_CHECK(!items.empty(), "grounding_training_step: no item");
  optimizer.zero_grad();
  const double scale = 1.0 / double(items.size());
  // total, token, l1, giou, bce, dice, selection bce, selection dice
  torch::Tensor sums = torch::zeros({8}, torch::kFloat64);
  for (size_t i = size_t(engine.rank()); i < items.size(); i += size_t(engine.world_size())) {
    const GroundingRoom& room = rooms[items[i].first];
    std::vector<std::string> texts;
    for (size_t u : items[i].second) texts.push_back(room.utterances[u].text);
    const TokenBatch batch = net->tokenize(texts);
    torch::Tensor kept;
    const GroundingScene scene =
        subsample_scene(room.scene, net->config().max_vertices, step_seed * 1000003ull + uint64_t(i), &kept);
    std::vector<GroundingTarget> targets;
    const double length_scale = scene.frame().scale;
    for (size_t b = 0; b < items[i].second.size(); ++b) {
      targets.push_back(gt_target(room, kept, items[i].second[b], batch, int64_t(b)));
      targets.back().length_scale = length_scale;
    }
    const GroundingLossTerms l = grounding_loss(net->forward(scene, batch), targets, ~batch.padding, config.loss);
    (l.total * scale).backward();
    sums += torch::tensor({l.total.item<double>(), l.token, l.l1, l.giou, l.mask_bce, l.mask_dice, l.selection_bce,
                           l.selection_dice},
                          torch::kFloat64) *
            scale;
  }
  const std::vector<torch::Tensor> params = net->parameters();
  engine.all_reduce_gradients(params);
  engine.all_reduce_sum({sums});
  if (config.grad_clip_norm > 0) torch::nn::utils::clip_grad_norm_(params, config.grad_clip_norm);
  optimizer.step();
  if (terms) {
    terms->token = sums[1].item<double>();
    terms->l1 = sums[2].item<double>();
    terms->giou = sums[3].item<double>();
    terms->mask_bce = sums[4].item<double>();
    terms->mask_dice = sums[5].item<double>();
    terms->selection_bce = sums[6].item<double>();
    terms->selection_dice = sums[7].item<double>();
  }
  return sums[0].item<double>();
}

GroundingTrainingResult train_grounding(const GroundingTrainingConfig& c, const RoomMappers& mappers,
                                        const std::string& cache_dir, const std::string& checkpoint_path,
                                        bool resume, const DistributedContext& engine, GroundingNet initial) {
  c.validate("train_grounding");
  if (initial && resume) throw Error("train_grounding: initial weights (--from) and --resume exclude each other");
  GroundingTrainingResult res;
  auto t0 = Clock::now();
  // Rank 0 maps (or reads) the rooms first; the others then read its cache.
  // Rooms of the generator's "test" split are left to the benchmark.
  std::vector<uint64_t> seeds;
  for (uint64_t seed : c.seeds()) {
    if (synth::split_for_seed(seed, c.synth.referring) != "test") seeds.push_back(seed);
  }
  std::vector<GroundingRoom> rooms;
  if (!engine.primary()) engine.barrier();
  rooms = prepare_grounding_rooms(c, seeds, c.mapping, mappers, cache_dir, c.object_points, c.input);
  if (engine.primary()) engine.barrier();
  res.data_time_s = seconds_since(t0);
  std::vector<size_t> train, val;
  for (size_t r = 0; r < rooms.size(); ++r) (rooms[r].split == "val" ? val : train).push_back(r);
  if (train.empty()) throw Error("train_grounding: no room of the \"train\" split among the seeds; add training seeds");
  res.train_rooms = int(train.size());
  res.val_rooms = int(val.size());

  GroundingNetConfig nc = initial ? initial->config() : c.net;
  if (nc.vocabulary.size() <= 2) {
    const synth::SemanticTable table(c.synth.semantics);
    std::set<std::string> compounds;
    for (const auto& w : table.categories()) {
      if (w.find('_') != std::string::npos) compounds.insert(w);
    }
    std::vector<std::string> texts;
    for (size_t r : train)
      for (const auto& u : rooms[r].utterances) texts.push_back(u.text);
    nc.vocabulary = TextVocabulary::from_texts(texts, compounds);
  }
  std::vector<std::vector<bool>> usable;  // empty: every utterance steps
  if (c.skip_unseen_targets) usable.resize(rooms.size());
  for (size_t r : train) {
    res.utterances += int(rooms[r].utterances.size());
    const std::vector<bool> seen = targets_seen(rooms[r]);
    res.unseen_target_utterances += int(std::count(seen.begin(), seen.end(), false));
    if (c.skip_unseen_targets) usable[r] = seen;
  }
  spdlog::info("train grounding: {} of the {} training utterances name a target without a map vertex ({})",
               res.unseen_target_utterances, res.utterances,
               c.skip_unseen_targets ? "left out of the steps" : "kept: skip_unseen_targets is off");
  // A cloud's features are the lifted ones already (the word vectors' space).
  if (nc.vl_input == "decoded" && c.input.kind == "map") decode_grounding_rooms(rooms, mappers.vl_decoder);
  torch::manual_seed(c.seed);
  GroundingNet net(nc, synthetic_word_vectors(nc.vocabulary, synth::SemanticTable(c.synth.semantics)));
  if (initial) {
    torch::NoGradGuard no_grad;
    const auto from = initial->named_parameters(true);
    for (auto& p : net->named_parameters(true)) p.value().copy_(from[p.key()]);
    const auto from_buffers = initial->named_buffers(true);
    for (auto& b : net->named_buffers(true)) b.value().copy_(from_buffers[b.key()]);
  }
  net->train();
  engine.broadcast_from_primary(net->parameters());
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(c.learning_rate));
  std::vector<torch::Tensor> swa;
  for (const auto& p : net->parameters()) swa.push_back(torch::zeros_like(p));
  int swa_count = 0, start = 0;
  if (resume) {
    start = gt_load(checkpoint_path, net, opt, swa, swa_count, c, res);
    res.resumed_from_epoch = start;
    spdlog::info("train grounding: resumed from '{}' at epoch {}", checkpoint_path, start);
    // An uninterrupted run of c.epochs holds the average of the window's
    // epochs before `start`. A checkpoint of a run with other --epochs
    // averaged another window; its weights of the new window's earlier
    // epochs are gone, so the average restarts.
    const int window_start = c.epochs - c.swa_epochs;
    const int expected = std::max(0, start - window_start);
    if (swa_count != expected) {
      spdlog::warn("train grounding: the checkpoint averaged {} epochs, a run of {} epochs holds {} at epoch {}; the "
                   "weight average restarts at epoch {}",
                   swa_count, c.epochs, expected, start, std::max(start, window_start) + 1);
      for (auto& t : swa) t.zero_();
      swa_count = 0;
    }
  }
  const int64_t per_step = c.items_per_step;
  if (per_step % engine.world_size() != 0) {
    throw Error("train_grounding: items_per_step (" + std::to_string(per_step) + ") must be a multiple of WORLD_SIZE (" +
                std::to_string(engine.world_size()) + ")");
  }
  int64_t steps_per_epoch = int64_t(epoch_items(rooms, train, c.utterances_per_item, c.max_utterances_per_room, c.seed, 0, usable).size()) / per_step;
  if (steps_per_epoch == 0) throw Error("train_grounding: fewer items than items_per_step");
  t0 = Clock::now();
  Progress progress("grounding", int64_t(c.epochs - start) * steps_per_epoch);
  for (int epoch = start; epoch < c.epochs; ++epoch) {
    const GroundingItems items = epoch_items(rooms, train, c.utterances_per_item, c.max_utterances_per_room, c.seed, epoch, usable);
    GroundingTrainingResult::Epoch e;
    const int64_t steps = int64_t(items.size()) / per_step;
    for (int64_t s = 0; s < steps; ++s) {
      const GroundingItems step(items.begin() + s * per_step, items.begin() + (s + 1) * per_step);
      GroundingLossTerms t;
      const uint64_t step_seed = (c.seed + 1) * 7919ull + uint64_t(epoch) * 100003ull + uint64_t(s);
      const double total = grounding_training_step(net, opt, rooms, step, c, engine, step_seed, &t);
      e.total += total / double(steps);
      e.token += t.token / double(steps);
      e.l1 += t.l1 / double(steps);
      e.giou += t.giou / double(steps);
      e.mask_bce += t.mask_bce / double(steps);
      e.mask_dice += t.mask_dice / double(steps);
      e.selection += (t.selection_bce + t.selection_dice) / double(steps);
      char note[160];
      std::snprintf(note, sizeof(note), "epoch %d loss %.3f (token %.3f l1 %.3f giou %.3f bce %.3f dice %.3f sel %.3f)",
                    epoch + 1, total, t.token, t.l1, t.giou, t.mask_bce, t.mask_dice,
                    t.selection_bce + t.selection_dice);
      progress.set_note(note);
      progress.advance();
    }
    res.history.push_back(e);
    if (epoch >= c.epochs - c.swa_epochs) {
      torch::NoGradGuard no_grad;
      const auto params = net->parameters();
      for (size_t k = 0; k < swa.size(); ++k) swa[k].mul_(double(swa_count) / (swa_count + 1)).add_(params[k] / (swa_count + 1));
      ++swa_count;
    }
    engine.all_reduce_mean(running_buffers(net));
    res.epochs_done = epoch + 1;
    const bool last = epoch + 1 == c.epochs;
    if (engine.primary() && !checkpoint_path.empty() &&
        (last || (c.checkpoint_every > 0 && (epoch + 1) % c.checkpoint_every == 0))) {
      gt_save(checkpoint_path, epoch + 1, net, opt, swa, swa_count, c, res);
    }
    spdlog::info(
        "train grounding: epoch {} loss {:.4f} (token {:.4f}, L1 {:.4f}, GIoU {:.4f}, BCE {:.4f}, dice {:.4f}, "
        "selection {:.4f})",
        epoch + 1, e.total, e.token, e.l1, e.giou, e.mask_bce, e.mask_dice, e.selection);
  }
  progress.finish();
  res.epochs_done = std::max(res.epochs_done, start);
  if (swa_count > 0) {
    torch::NoGradGuard no_grad;
    const auto params = net->parameters();
    for (size_t k = 0; k < swa.size(); ++k) params[k].copy_(swa[k]);
    recompute_batch_norm(net, rooms, train);
  }
  res.train_time_s = seconds_since(t0);
  net->eval();
  std::vector<GroundingRoom> val_rooms, train_rooms;
  for (size_t r : val) val_rooms.push_back(rooms[r]);
  for (size_t r : train) train_rooms.push_back(rooms[r]);
  res.validation = evaluate_grounding(net, val_rooms);
  res.training = evaluate_grounding(net, train_rooms);
  for (auto& p : net->parameters()) p.set_requires_grad(false);
  res.net = net;
  spdlog::info("train grounding: validation Acc@25 {:.3f} Acc@50 {:.3f} ({} queries), training Acc@25 {:.3f}",
               res.validation.all.acc25(), res.validation.all.acc50(), res.validation.all.n, res.training.all.acc25());
  return res;
}

}  // namespace higs
