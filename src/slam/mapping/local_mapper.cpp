#include "slam/mapping/local_mapper.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "core/base/error.h"
#include "core/base/clock.h"
#include "core/grid/grid_allocation.h"
#include "slam/sdf/observed_grid.h"
#include "slam/sdf/row_adam.h"
#include "slam/mapping/sdf_encoder_init.h"
#include "slam/semantics/fused_vl_cost.h"
#include "slam/semantics/vl_encoder_init.h"
#include "slam/semantics/vl_loss.h"
#include "slam/sdf/fused_sdf_cost.h"

namespace higs {

LocalMappingConfig LocalMappingConfig::from_json(const Json& j, const std::string& path) {
  LocalMappingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("learning_rate", c.learning_rate);
  r.get("coarse_only_epochs", c.coarse_only_epochs);
  r.get("observed_voxel_m", c.observed_voxel_m);
  r.get("initialisation", c.initialisation);
  r.get("decoder_learning_rate", c.decoder_learning_rate);
  r.get("grid_optimiser", c.grid_optimiser);
  r.get("fused_cost", c.fused_cost);
  r.section("grid", c.grid);
  r.section("init", c.init);
  r.section("vl", c.vl);
  r.finish();
  c.validate(path);
  return c;
}

Json LocalMappingConfig::to_json() const {
  Json j = {{"learning_rate", learning_rate},
            {"coarse_only_epochs", coarse_only_epochs},
            {"observed_voxel_m", observed_voxel_m},
            {"initialisation", initialisation},
            {"decoder_learning_rate", decoder_learning_rate},
            {"grid_optimiser", grid_optimiser},
            {"fused_cost", fused_cost},
            {"grid", grid.to_json()},
            {"init", init.to_json()},
            {"vl", vl.to_json()}};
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
  config_require(initialisation == "full" || initialisation == "no-e" || initialisation == "no-ed",
                 p + "initialisation", "must be \"full\", \"no-e\" or \"no-ed\"", initialisation);
  config_require(std::isfinite(decoder_learning_rate) && decoder_learning_rate > 0,
                 p + "decoder_learning_rate", "must be > 0", decoder_learning_rate);
  config_require(grid_optimiser == "lazy_adam" || grid_optimiser == "adam", p + "grid_optimiser",
                 "must be \"lazy_adam\" or \"adam\"", grid_optimiser);
  grid.validate(p + "grid");
  init.validate(p + "init");
  vl.validate(p + "vl");
}

SdfLossTerms sdf_samples_loss(const HierarchicalGrid& grid, SdfDecoder& decoder,
                              const SdfSamples& samples, const SdfLossConfig& config) {
  const auto pred = decoder->forward(grid->query(samples.points));
  return sdf_loss(pred, samples.bound, config);
}

RayBank make_ray_bank(const std::vector<Frame>& frames, const SdfSamplingConfig& sampling) {
  RayBank bank(sampling.min_depth_m, sampling.max_depth_m);
  int64_t rays = 0;
  for (const auto& f : frames) rays += frame_ray_capacity(f);
  bank.reserve(rays);
  for (const auto& f : frames) bank.add_frame(f);
  return bank;
}

SdfSamples encoder_samples(const RayBank& bank, const SdfFitSchedule& c, at::Generator gen) {
  const auto frames = bank.frames_with_rays();
  SdfSamplingConfig sampling = c.sampling;
  const int64_t nf = std::max<int64_t>(1, frames.size(0));
  sampling.rays_per_frame = int(std::max<int64_t>(sampling.rays_per_frame, (c.min_rays_per_epoch + nf - 1) / nf));
  return sample_sdf_rays(bank, frames, sampling, gen);
}

LocalMappingResult map_local(const RayBank& bank, SdfDecoder decoder, const LocalMappingConfig& c,
                             std::vector<SdfEncoder> encoders, const MappingEpochCallback& on_epoch,
                             const VlMappingInput& vl) {
  c.validate("mapping");
  const auto t_start = Clock::now();
  LocalMappingResult out;
  if (bank.num_frames() == 0 || bank.num_rays() == 0) {
    throw Error("map_local: the frames hold no valid depth in (" +
                std::to_string(c.sampling.min_depth_m) + ", " +
                std::to_string(c.sampling.max_depth_m) + "] m");
  }
  if (c.initialisation == "full" && encoders.empty()) {
    throw Error("map_local: initialisation \"full\" needs the SDF encoders (weights/sdf_encoder_l*.pt)");
  }

  // Grid over the observed points; the decoder frozen (Sec. 4.1: only F is
  // optimised), except for the "no-ed" ablation.
  auto t0 = Clock::now();
  const GridSpec spec = build_grid_spec(bank.surface_points(c.grid.max_points, c.seed), c.grid);
  if (decoder->config().input_dim != spec.total_feature_dim()) {
    throw Error("map_local: the decoder takes " + std::to_string(decoder->config().input_dim) +
                " features but the grid levels give " + std::to_string(spec.total_feature_dim()));
  }
  torch::manual_seed(c.seed);
  HierarchicalGrid grid(spec, c.init);
  // Sparse geometry levels hold only the near-surface band (Sec. 4.1's sparse
  // grids used for the SDF too): free space far from surfaces is left to the
  // dense coarser levels.
  if (std::any_of(spec.levels.begin(), spec.levels.end(), [](const LevelSpec& l) { return l.sparse; })) {
    grid->allocate_near(bank.surface_points(c.grid.sparse_points, c.seed + 3), c.grid.sparse_distance_m);
  }
  const bool train_decoder = c.initialisation == "no-ed";
  if (train_decoder) {
    decoder = SdfDecoder(decoder->config());  // from scratch, seeded above
    decoder->train();
  } else {
    decoder->eval();
    for (auto& p : decoder->parameters()) p.set_requires_grad(false);
  }
  const double obs_voxel =
      c.observed_voxel_m > 0 ? c.observed_voxel_m : spec.levels.back().voxel_size_m;
  ObservedGridBuilder observed(spec, obs_voxel);
  std::vector<RowAdamGroup> groups;
  groups.push_back({grid->parameters(), c.learning_rate, c.grid_optimiser == "lazy_adam"});
  if (train_decoder) groups.push_back({decoder->parameters(), c.decoder_learning_rate, false});
  // Joint VL mapping (Sec. 3.1): the sparse VL grid over the same bounds,
  // allocated around the lifted points, in the same optimiser.
  const bool map_vl = vl.features != nullptr && vl.features->num_points() > 0;
  VlDecoder vl_decoder = vl.decoder;
  if (map_vl) {
    if (!vl_decoder) throw Error("map_local: joint VL mapping needs a VL decoder");
    if (vl.features->num_frames() != bank.num_frames()) {
      throw Error("map_local: the feature bank holds " + std::to_string(vl.features->num_frames()) +
                  " frames, the ray bank " + std::to_string(bank.num_frames()) + " (one entry per frame, same order)");
    }
    out.vl_grid = build_vl_grid(vl_grid_spec(spec, c.vl), vl.features->points(), c.vl);
    if (vl_decoder->config().input_dim != out.vl_grid->spec().total_feature_dim() ||
        vl_decoder->config().output_dim != vl.features->feature_dim()) {
      throw Error("map_local: the VL decoder maps " + std::to_string(vl_decoder->config().input_dim) + " -> " +
                  std::to_string(vl_decoder->config().output_dim) + " features but the VL grid gives " +
                  std::to_string(out.vl_grid->spec().total_feature_dim()) + " and the frames carry " +
                  std::to_string(vl.features->feature_dim()));
    }
    if (train_decoder) {
      vl_decoder = VlDecoder(vl_decoder->config());
      vl_decoder->train();
      groups.push_back({vl_decoder->parameters(), c.decoder_learning_rate, false});
    } else {
      vl_decoder->eval();
      for (auto& p : vl_decoder->parameters()) p.set_requires_grad(false);
    }
    groups.push_back({out.vl_grid->parameters(), c.vl.learning_rate, c.vl.optimiser == "lazy_adam"});
    out.vl_decoder = vl_decoder;
  }
  RowAdam opt(std::move(groups));
  out.timings.setup_s = seconds_since(t0);

  if (c.initialisation == "full") {
    // Algorithm 1, lines 2-4: samples of every frame, features level by level.
    t0 = Clock::now();
    auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed + 7);
    const SdfSamples s = encoder_samples(bank, c, gen);
    observed.add(s.points);  // a 0-epoch map is observed where the encoders looked
    // The CNN encoders predict every vertex; a sparse level keeps its rows.
    const auto features = encode_sdf_levels(spec, decoder, encoders, s, c.loss);
    for (int l = 0; l < spec.num_levels(); ++l) {
      if (!spec.levels[l].sparse) {
        grid->set_level(l, features[l]);
      } else {
        const auto index = grid->level_index(l);
        grid->set_level(l, features[l].index_select(0, stored_vertex_ids(index)), index);
      }
    }
    out.timings.encoder_s = seconds_since(t0);
  }
  if (map_vl && c.initialisation == "full") {
    // The VL grid's levels from the VL encoders, from every lifted point (Sec. 3.2).
    if (vl.encoders.empty()) {
      throw Error("map_local: initialisation \"full\" with semantics needs the VL encoders "
                  "(weights/vl_encoder_l*.pt; or --init no-e)");
    }
    t0 = Clock::now();
    torch::NoGradGuard no_grad;
    std::vector<VlEncoder> enc = vl.encoders;
    for (auto& e : enc) e->eval();
    const VlEncoding e =
        encode_vl_levels(out.vl_grid, vl_decoder, enc, vl.features->points(), vl.features->feature_table(), false,
                         vl.features->target_rows());
    for (int l = 0; l < out.vl_grid->num_levels(); ++l) out.vl_grid->set_level(l, e.features[size_t(l)], out.vl_grid->level_index(l));
    out.timings.encoder_s += seconds_since(t0);
  }
  SdfField field(grid, decoder);
  if (on_epoch) on_epoch(0, field);
  if (map_vl && vl.on_epoch) vl.on_epoch(0, out.vl_grid, vl_decoder);

  const SdfPredictor predict = [&](const torch::Tensor& p) { return decoder->forward(grid->query(p)); };
  const SdfCost cost = c.fused_cost && !train_decoder
                           ? SdfCost([&](const SdfSamples& s) { return fused_sdf_cost(grid->query(s.points), s.bound, *decoder, c.loss); })
                           : sdf_cost_of(predict, c.loss);
  SdfFitHooks hooks;
  hooks.before_epoch = [&](int epoch) {
    for (int l = 1; l < spec.num_levels(); ++l) grid->set_level_enabled(l, epoch >= c.coarse_only_epochs);
  };
  if (on_epoch || (map_vl && vl.on_epoch)) {
    hooks.after_epoch = [&](int done) {
      if (map_vl && vl.on_epoch) vl.on_epoch(done, out.vl_grid, vl_decoder);
      if (!on_epoch) return;
      std::vector<bool> was(spec.num_levels());
      for (int l = 0; l < spec.num_levels(); ++l) was[l] = grid->level_enabled(l), grid->set_level_enabled(l, true);
      on_epoch(done, field);
      for (int l = 0; l < spec.num_levels(); ++l) grid->set_level_enabled(l, was[l]);
    };
  }
  std::optional<FusedVlCost> fused_vl;
  if (map_vl) {
    // L = L_sdf + weight * L_vl over lifted points of the step's frames.
    // The fused cost reads the bank's per-mask table, precomputed once.
    if (c.fused_cost && !train_decoder) fused_vl.emplace(*vl_decoder, vl.features->feature_table());
    hooks.extra_cost = [&](const torch::Tensor& ids, at::Generator& gen) {
      const VlSamples s = vl.features->sample(ids, c.vl.points_per_frame, gen);
      const torch::Tensor f = out.vl_grid->query(s.points);
      return c.vl.weight * (fused_vl ? (*fused_vl)(f, s.rows) : cosine_feature_loss(vl_decoder->forward(f), s.targets));
    };
  }
  fit_sdf(bank, cost, opt, c, observed, "map", out, out.timings, hooks);
  for (int l = 0; l < spec.num_levels(); ++l) grid->set_level_enabled(l, true);
  if (train_decoder) {
    decoder->eval();
    for (auto& p : decoder->parameters()) p.set_requires_grad(false);
    if (map_vl) {
      vl_decoder->eval();
      for (auto& p : vl_decoder->parameters()) p.set_requires_grad(false);
    }
  }

  out.field = field;
  out.observed = observed.build();
  out.timings.total_s = seconds_since(t_start);
  return out;
}

}  // namespace higs
