#include "slam/sdf/sdf_fit.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/base/error.h"
#include "core/base/memory_budget.h"
#include "core/base/progress.h"
#include "core/base/clock.h"
#include "slam/sdf/row_adam.h"

namespace higs {
namespace {


Json to_json_array(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(x);
  return a;
}

}  // namespace

void SdfFitSchedule::read(ConfigReader& r) {
  r.get("epochs", epochs);
  r.get("frames_per_batch", frames_per_batch);
  r.get("shuffle_frames", shuffle_frames);
  r.get("seed", seed);
  r.get("min_rays_per_epoch", min_rays_per_epoch);
  r.section("sampling", sampling);
  r.section("loss", loss);
}

void SdfFitSchedule::write(Json& j) const {
  j["epochs"] = epochs;
  j["frames_per_batch"] = frames_per_batch;
  j["shuffle_frames"] = shuffle_frames;
  j["seed"] = seed;
  j["min_rays_per_epoch"] = min_rays_per_epoch;
  j["sampling"] = sampling.to_json();
  j["loss"] = loss.to_json();
}

void SdfFitSchedule::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(epochs >= 0, p + "epochs", "must be >= 0", epochs);
  config_require(frames_per_batch > 0, p + "frames_per_batch", "must be > 0", frames_per_batch);
  config_require(min_rays_per_epoch >= 0, p + "min_rays_per_epoch", "must be >= 0",
                 min_rays_per_epoch);
  sampling.validate(p + "sampling");
  loss.validate(p + "loss");
  // One step holds frames_per_batch * rays_per_frame * samples_per_ray
  // samples with their grid features, decoder activations and gradients:
  // about 1 KiB each (measured order of magnitude for the default decoder).
  const double samples = double(frames_per_batch) * sampling.rays_per_frame * sampling.samples_per_ray();
  require_memory(samples * 1024.0, p + "sampling.rays_per_frame = " + std::to_string(sampling.rays_per_frame),
                 std::to_string(frames_per_batch) + " frames x " + std::to_string(sampling.samples_per_ray()) +
                     " samples per ray per step at about 1 KiB per sample");
}

int64_t SdfFitSchedule::passes_per_epoch(int64_t frames) const {
  const int64_t rays = std::max<int64_t>(1, frames * sampling.rays_per_frame);
  return std::max<int64_t>(1, (min_rays_per_epoch + rays - 1) / rays);
}

Json MappingTimings::to_json() const {
  return {{"setup_s", setup_s},       {"encoder_s", encoder_s}, {"sampling_s", sampling_s}, {"forward_s", forward_s},
          {"backward_s", backward_s}, {"step_s", step_s},         {"observed_s", observed_s},
          {"extra_s", extra_s},       {"total_s", total_s}};
}

Json SdfFitHistory::history_json() const {
  Json j = {{"loss", to_json_array(epoch_loss)},
            {"near_surface", to_json_array(epoch_near_surface)},
            {"free_space", to_json_array(epoch_free_space)}};
  if (!epoch_extra.empty()) j["extra"] = to_json_array(epoch_extra);
  return j;
}

SdfCost sdf_cost_of(const SdfPredictor& predict, const SdfLossConfig& loss) {
  return [predict, loss](const SdfSamples& s) { return sdf_loss(predict(s.points), s.bound, loss); };
}

void fit_sdf(const RayBank& bank, const SdfPredictor& predict, torch::optim::Optimizer& opt,
             const SdfFitSchedule& c, ObservedGridBuilder& observed, const std::string& label,
             SdfFitHistory& history, MappingTimings& timings, const SdfFitHooks& hooks) {
  fit_sdf(bank, sdf_cost_of(predict, c.loss), opt, c, observed, label, history, timings, hooks);
}

void fit_sdf(const RayBank& bank, const SdfCost& cost, torch::optim::Optimizer& opt,
             const SdfFitSchedule& c, ObservedGridBuilder& observed, const std::string& label,
             SdfFitHistory& history, MappingTimings& timings, const SdfFitHooks& hooks) {
  c.validate(label);
  if (bank.num_frames() == 0 || bank.num_rays() == 0) {
    throw Error(label + ": the frames hold no valid depth in (" +
                std::to_string(c.sampling.min_depth_m) + ", " +
                std::to_string(c.sampling.max_depth_m) + "] m");
  }
  auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed);
  const auto frames = bank.frames_with_rays();
  const int64_t nf = frames.size(0);
  const int64_t passes = c.passes_per_epoch(nf);
  const int64_t batches_per_pass = (nf + c.frames_per_batch - 1) / c.frames_per_batch;
  const int64_t batches = passes * batches_per_pass;
  if (passes > 1) {
    spdlog::info("{}: {} frames with rays; each epoch visits them {} times (min_rays_per_epoch {})",
                 label, nf, passes, c.min_rays_per_epoch);
  }
  Progress progress(label, int64_t(c.epochs) * batches);
  for (int epoch = 0; epoch < c.epochs; ++epoch) {
    if (hooks.before_epoch) hooks.before_epoch(epoch);
    auto sum_total = torch::zeros({}, torch::kFloat64);
    auto sum_near = torch::zeros({}, torch::kFloat64);
    auto sum_free = torch::zeros({}, torch::kFloat64);
    auto sum_extra = torch::zeros({}, torch::kFloat64);
    for (int64_t pass = 0; pass < passes; ++pass) {
      const auto order =
          c.shuffle_frames ? frames.index_select(0, torch::randperm(nf, gen, torch::kInt64)) : frames;
      for (int64_t b = 0; b < batches_per_pass; ++b) {
        auto t0 = Clock::now();
        const auto ids = order.slice(0, b * c.frames_per_batch,
                                     std::min<int64_t>(nf, (b + 1) * c.frames_per_batch));
        const SdfSamples s = sample_sdf_rays(bank, ids, c.sampling, gen);
        timings.sampling_s += seconds_since(t0);

        t0 = Clock::now();
        observed.add(s.points);
        timings.observed_s += seconds_since(t0);

        t0 = Clock::now();
        // RowAdam takes the backward pass's gradient tensors as they are
        // (no zero-fill, no accumulation pass over the whole grid).
        if (auto* row_adam = dynamic_cast<RowAdam*>(&opt)) {
          row_adam->clear_gradients();
        } else {
          opt.zero_grad();
        }
        const SdfLossTerms loss = cost(s);
        torch::Tensor total = loss.total;
        if (hooks.extra_cost) {
          const auto te = Clock::now();
          const torch::Tensor extra = hooks.extra_cost(ids, gen);
          total = total + extra;
          sum_extra += extra.detach();
          timings.extra_s += seconds_since(te);
        }
        timings.forward_s += seconds_since(t0);
        t0 = Clock::now();
        total.backward();
        timings.backward_s += seconds_since(t0);
        t0 = Clock::now();
        opt.step();
        timings.step_s += seconds_since(t0);

        sum_total += total.detach();
        sum_near += loss.near_surface.detach();
        sum_free += loss.free_space.detach();
        history.samples += s.points.size(0);
        ++history.steps;
        progress.advance();
      }
    }
    // One read per epoch (no .item() in the inner loop).
    history.epoch_loss.push_back(sum_total.item<double>() / double(batches));
    history.epoch_near_surface.push_back(sum_near.item<double>() / double(batches));
    history.epoch_free_space.push_back(sum_free.item<double>() / double(batches));
    if (hooks.extra_cost) history.epoch_extra.push_back(sum_extra.item<double>() / double(batches));
    char note[96];
    std::snprintf(note, sizeof(note), "epoch %d loss %.4f", epoch + 1, history.epoch_loss.back());
    progress.set_note(note);
    spdlog::debug("{}: epoch {}/{} loss {:.5f} (near {:.5f}, free {:.5f})", label, epoch + 1,
                  c.epochs, history.epoch_loss.back(), history.epoch_near_surface.back(),
                  history.epoch_free_space.back());
    if (hooks.after_epoch) hooks.after_epoch(epoch + 1);
  }
  progress.finish();
}

}  // namespace higs
