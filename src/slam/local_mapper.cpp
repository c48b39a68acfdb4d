#include "slam/local_mapper.h"


#include <chrono>
#include <cmath>

#include "core/error.h"
#include "slam/observed_grid.h"

namespace higs {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

LocalMappingConfig LocalMappingConfig::from_json(const Json& j, const std::string& path) {
  LocalMappingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("learning_rate", c.learning_rate);
  r.get("coarse_only_epochs", c.coarse_only_epochs);
  r.get("observed_voxel_m", c.observed_voxel_m);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.finish();
  c.validate(path);
  return c;
}

Json LocalMappingConfig::to_json() const {
  Json j = {{"learning_rate", learning_rate},
            {"coarse_only_epochs", coarse_only_epochs},
            {"observed_voxel_m", observed_voxel_m},
            {"grid", grid.to_json()},
            {"init", init.to_json()}};
  write(j);
  return j;
}

void LocalMappingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  SdfFitSchedule::validate(path);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate",
                 "must be > 0", learning_rate);
  config_require(coarse_only_epochs >= 0, p + "coarse_only_epochs", "must be >= 0",
                 coarse_only_epochs);
  config_require(std::isfinite(observed_voxel_m) && observed_voxel_m >= 0, p + "observed_voxel_m",
                 "must be >= 0 (0 = finest level voxel)", observed_voxel_m);
  grid.validate(p + "grid");
  init.validate(p + "init");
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
  out.timings.setup_s = seconds_since(t0);

  const SdfPredictor predict = [&](const torch::Tensor& p) { return decoder->forward(grid->query(p)); };
  SdfFitHooks hooks;
  hooks.before_epoch = [&](int epoch) {
    for (int l = 1; l < spec.num_levels(); ++l) grid->set_level_enabled(l, epoch >= c.coarse_only_epochs);
  };
  fit_sdf(bank, predict, opt, c, observed, "map", out, out.timings, hooks);
  for (int l = 0; l < spec.num_levels(); ++l) grid->set_level_enabled(l, true);

  out.field = SdfField(grid, decoder);
  out.observed = observed.build();
  out.timings.total_s = seconds_since(t_start);
  return out;
}

}  // namespace higs
