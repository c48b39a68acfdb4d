#include "slam/local_mapper.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "core/error.h"
#include "core/progress.h"
#include "slam/observed_grid.h"

namespace higs {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

Json to_json_array(const std::vector<double>& v) {
  Json a = Json::array();
  for (double x : v) a.push_back(x);
  return a;
}

}  // namespace

LocalMappingConfig LocalMappingConfig::from_json(const Json& j, const std::string& path) {
  LocalMappingConfig c;
  ConfigReader r(j, path);
  r.get("epochs", c.epochs);
  r.get("frames_per_batch", c.frames_per_batch);
  r.get("learning_rate", c.learning_rate);
  r.get("coarse_only_epochs", c.coarse_only_epochs);
  r.get("shuffle_frames", c.shuffle_frames);
  r.get("seed", c.seed);
  r.get("observed_voxel_m", c.observed_voxel_m);
  r.section("sampling", c.sampling);
  r.section("loss", c.loss);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.finish();
  c.validate(path);
  return c;
}

Json LocalMappingConfig::to_json() const {
  return {{"epochs", epochs},
          {"frames_per_batch", frames_per_batch},
          {"learning_rate", learning_rate},
          {"coarse_only_epochs", coarse_only_epochs},
          {"shuffle_frames", shuffle_frames},
          {"seed", seed},
          {"observed_voxel_m", observed_voxel_m},
          {"sampling", sampling.to_json()},
          {"loss", loss.to_json()},
          {"grid", grid.to_json()},
          {"init", init.to_json()}};
}

void LocalMappingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(epochs >= 0, p + "epochs", "must be >= 0", epochs);
  config_require(frames_per_batch > 0, p + "frames_per_batch", "must be > 0", frames_per_batch);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate",
                 "must be > 0", learning_rate);
  config_require(coarse_only_epochs >= 0, p + "coarse_only_epochs", "must be >= 0",
                 coarse_only_epochs);
  config_require(std::isfinite(observed_voxel_m) && observed_voxel_m >= 0, p + "observed_voxel_m",
                 "must be >= 0 (0 = finest level voxel)", observed_voxel_m);
  sampling.validate(p + "sampling");
  loss.validate(p + "loss");
  grid.validate(p + "grid");
  init.validate(p + "init");
}

Json MappingTimings::to_json() const {
  return {{"setup_s", setup_s},       {"sampling_s", sampling_s}, {"forward_s", forward_s},
          {"backward_s", backward_s}, {"step_s", step_s},         {"observed_s", observed_s},
          {"total_s", total_s}};
}

Json LocalMappingResult::history_json() const {
  return {{"loss", to_json_array(epoch_loss)},
          {"near_surface", to_json_array(epoch_near_surface)},
          {"free_space", to_json_array(epoch_free_space)}};
}

SdfLossTerms sdf_samples_loss(const HierarchicalGrid& grid, SdfDecoder& decoder,
                              const SdfSamples& samples, const SdfLossConfig& config) {
  const auto pred = decoder->forward(grid->query(samples.points));
  return sdf_loss(pred, samples.bound, config);
}

RayBank make_ray_bank(const std::vector<Frame>& frames, const SdfSamplingConfig& sampling) {
  RayBank bank(sampling.min_depth_m, sampling.max_depth_m);
  for (const auto& f : frames) bank.add_frame(f);
  return bank;
}

LocalMappingResult map_local(const RayBank& bank, SdfDecoder decoder,
                             const LocalMappingConfig& c) {
  c.validate("mapping");
  const auto t_start = Clock::now();
  LocalMappingResult out;
  if (bank.num_frames() == 0 || bank.num_rays() == 0) {
    throw Error("map_local: the frames hold no valid depth in (" +
                std::to_string(c.sampling.min_depth_m) + ", " +
                std::to_string(c.sampling.max_depth_m) + "] m");
  }

  // Grid over the observed points; the decoder frozen (Sec. 4.1: only F is optimised).
  auto t0 = Clock::now();
  const GridSpec spec = build_grid_spec(bank.surface_points(c.grid.max_points, c.seed), c.grid);
  if (decoder->config().input_dim != spec.total_feature_dim()) {
    throw Error("map_local: the decoder takes " + std::to_string(decoder->config().input_dim) +
                " features but the grid levels give " + std::to_string(spec.total_feature_dim()));
  }
  torch::manual_seed(c.seed);
  HierarchicalGrid grid(spec, c.init);
  decoder->eval();
  for (auto& p : decoder->parameters()) p.set_requires_grad(false);
  const double obs_voxel =
      c.observed_voxel_m > 0 ? c.observed_voxel_m : spec.levels.back().voxel_size_m;
  ObservedGridBuilder observed(spec, obs_voxel);
  torch::optim::Adam opt(grid->parameters(), torch::optim::AdamOptions(c.learning_rate));
  auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed);
  out.timings.setup_s = seconds_since(t0);

  const auto frames = bank.frames_with_rays();
  const int64_t nf = frames.size(0);
  const int64_t batches = (nf + c.frames_per_batch - 1) / c.frames_per_batch;
  Progress progress("map", int64_t(c.epochs) * batches);
  for (int epoch = 0; epoch < c.epochs; ++epoch) {
    const bool coarse_only = epoch < c.coarse_only_epochs;
    for (int l = 1; l < spec.num_levels(); ++l) grid->set_level_enabled(l, !coarse_only);
    const auto order =
        c.shuffle_frames ? frames.index_select(0, torch::randperm(nf, gen, torch::kInt64)) : frames;
    auto sum_total = torch::zeros({}, torch::kFloat64);
    auto sum_near = torch::zeros({}, torch::kFloat64);
    auto sum_free = torch::zeros({}, torch::kFloat64);
    for (int64_t b = 0; b < batches; ++b) {
      t0 = Clock::now();
      const auto ids = order.slice(0, b * c.frames_per_batch,
                                   std::min<int64_t>(nf, (b + 1) * c.frames_per_batch));
      const SdfSamples s = sample_sdf_rays(bank, ids, c.sampling, gen);
      out.timings.sampling_s += seconds_since(t0);

      t0 = Clock::now();
      observed.add(s.points);
      out.timings.observed_s += seconds_since(t0);

      t0 = Clock::now();
      opt.zero_grad();
      const SdfLossTerms loss = sdf_samples_loss(grid, decoder, s, c.loss);
      out.timings.forward_s += seconds_since(t0);
      t0 = Clock::now();
      loss.total.backward();
      out.timings.backward_s += seconds_since(t0);
      t0 = Clock::now();
      opt.step();
      out.timings.step_s += seconds_since(t0);

      sum_total += loss.total.detach();
      sum_near += loss.near_surface.detach();
      sum_free += loss.free_space.detach();
      out.samples += s.points.size(0);
      ++out.steps;
      progress.advance();
    }
    // One read per epoch (no .item() in the inner loop).
    out.epoch_loss.push_back(sum_total.item<double>() / double(batches));
    out.epoch_near_surface.push_back(sum_near.item<double>() / double(batches));
    out.epoch_free_space.push_back(sum_free.item<double>() / double(batches));
    char note[96];
    std::snprintf(note, sizeof(note), "epoch %d loss %.4f", epoch + 1, out.epoch_loss.back());
    progress.set_note(note);
    spdlog::debug("map: epoch {}/{} loss {:.5f} (near {:.5f}, free {:.5f})", epoch + 1, c.epochs,
                  out.epoch_loss.back(), out.epoch_near_surface.back(), out.epoch_free_space.back());
  }
  progress.finish();
  for (int l = 0; l < spec.num_levels(); ++l) grid->set_level_enabled(l, true);

  out.field = SdfField(grid, decoder);
  out.observed = observed.build();
  out.timings.total_s = seconds_since(t_start);
  return out;
}

}  // namespace higs
