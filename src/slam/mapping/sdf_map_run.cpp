#include "slam/mapping/sdf_map_run.h"


#include <chrono>
#include <cmath>

#include "core/base/error.h"
#include "core/base/memory_budget.h"
#include "core/base/progress.h"
#include "core/base/clock.h"
#include "core/map/map_file.h"
#include "slam/semantics/feature_lifting.h"

#include <ATen/CPUGeneratorImpl.h>

namespace higs {
namespace {

// Non-finite values become null (JSON has no inf).

}  // namespace

SdfMapRunConfig SdfMapRunConfig::from_json(const Json& j, const std::string& path) {
  SdfMapRunConfig c;
  ConfigReader r(j, path);
  r.section("mapping", c.mapping);
  r.get("mesh_voxel_m", c.mesh_voxel_m);
  r.get("max_frames", c.max_frames);
  r.get("frame_stride", c.frame_stride);
  r.get("eval_observed_points", c.eval_observed_points);
  r.section("metrics", c.metrics);
  r.finish();
  c.validate(path);
  return c;
}

Json SdfMapRunConfig::to_json() const {
  return {{"mapping", mapping.to_json()},       {"mesh_voxel_m", mesh_voxel_m},
          {"max_frames", max_frames},           {"frame_stride", frame_stride},
          {"eval_observed_points", eval_observed_points}, {"metrics", metrics.to_json()}};
}

void SdfMapRunConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  mapping.validate(p + "mapping");
  config_require(std::isfinite(mesh_voxel_m) && mesh_voxel_m > 0, p + "mesh_voxel_m",
                 "must be > 0", mesh_voxel_m);
  config_require(max_frames >= 0, p + "max_frames", "must be >= 0 (0 = all)", max_frames);
  config_require(frame_stride > 0, p + "frame_stride", "must be > 0", frame_stride);
  config_require(eval_observed_points > 0, p + "eval_observed_points", "must be > 0",
                 eval_observed_points);
  metrics.validate(p + "metrics");
}

std::map<int, std::string> instance_category_names(const Dataset& ds) {
  std::map<int, std::string> names = {{-2, "wall"}, {-3, "floor"}, {-4, "ceiling"}};
  if (const auto* gt = ds.ground_truth()) {
    for (const auto& o : gt->objects) names[o.instance_id] = o.category;
  }
  return names;
}

SdfMapRunResult run_sdf_mapping(const Dataset& ds, SdfDecoder decoder, const SdfMapRunConfig& c,
                                std::vector<SdfEncoder> encoders, VlDecoder vl_decoder,
                                std::vector<VlEncoder> vl_encoders, bool mesh_and_evaluate) {
  c.validate("map");
  const auto t_start = Clock::now();
  SdfMapRunResult out;
  Json breakdown;

  // Load: frames into a ray bank (rendering, for the synthetic world).
  auto t0 = Clock::now();
  RayBank bank(c.mapping.sampling.min_depth_m, c.mapping.sampling.max_depth_m);
  int64_t n = (ds.size() + c.frame_stride - 1) / c.frame_stride;
  if (c.max_frames > 0) n = std::min(n, c.max_frames);
  if (n == 0) throw Error("map: dataset '" + ds.name() + "' has no frames");
  VlMappingConfig vc = c.mapping.vl;
  // Lifted points beyond the mapped depth range would fall outside the grid.
  vc.lifting.min_depth_m = std::max(vc.lifting.min_depth_m, c.mapping.sampling.min_depth_m);
  vc.lifting.max_depth_m = std::min(vc.lifting.max_depth_m, c.mapping.sampling.max_depth_m);
  FeatureBank features(vc.holdout_fraction, c.mapping.seed + 11);
  bool use_vl = false;
  {
    auto lift_gen = at::make_generator<at::CPUGeneratorImpl>(c.mapping.seed + 13);
    Progress progress("load frames", n);
    for (int64_t k = 0; k < n; ++k) {
      const Frame f = ds.frame(k * c.frame_stride);
      if (k == 0) {
        use_vl = vc.semantics == "on" || (vc.semantics == "auto" && frame_has_features(f));
        if (use_vl && !frame_has_features(f)) {
          throw Error("map: mapping.vl.semantics is \"on\" but frame 0 of '" + ds.name() +
                      "' carries no VL features (instance masks + feature table, or a dense map)");
        }
        if (use_vl && !vl_decoder) throw Error("map: joint VL mapping needs a VL decoder");
      }
      if (k == 0) bank.reserve(n * frame_ray_capacity(f));
      bank.add_frame(f);
      if (k == 0) {
        // Every frame's valid rays stay in memory (direction + depth, 16 B).
        const double rays = double(bank.num_rays());
        require_memory(double(n) * rays * 16.0, "map: " + std::to_string(n) + " frames of '" + ds.name() + "'",
                       "about " + std::to_string(int64_t(rays)) +
                           " depth rays per frame held in memory; map.max_frames or map.frame_stride thin them");
      }
      if (use_vl) {
        check_frame_features(f);
        features.add_frame(lift_frame_features(f, f.T_world_sensor, vc.lifting, lift_gen));
      }
      progress.advance();
    }
  }
  breakdown["load"] = seconds_since(t0);
  if (use_vl && features.num_points() == 0) {
    throw Error("map: the frames of '" + ds.name() + "' carry VL features but no mask pixel has depth in (" +
                std::to_string(vc.lifting.min_depth_m) + ", " + std::to_string(vc.lifting.max_depth_m) +
                "] m; nothing to map the VL field from (--semantics off maps the SDF only)");
  }

  t0 = Clock::now();
  VlMappingInput vl_input;
  if (use_vl) vl_input = {&features, vl_decoder, std::move(vl_encoders), {}};
  out.mapping = map_local(bank, decoder, c.mapping, std::move(encoders), {}, vl_input);
  breakdown["mapping"] = seconds_since(t0);
  out.map = SdfMap::single(out.mapping.field, out.mapping.observed);
  if (out.mapping.vl_grid) {
    out.map.submaps[0].vl = out.mapping.vl_grid;
    out.map.vl_decoder_hash = module_content_hash(*out.mapping.vl_decoder);
  }

  if (mesh_and_evaluate) {
    t0 = Clock::now();
    MarchingCubesConfig mesh_config;
    mesh_config.voxel_size_m = c.mesh_voxel_m;
    out.mesh = extract_sdf_map_mesh(out.map, mesh_config);
    breakdown["meshing"] = seconds_since(t0);
  }

  Json& m = out.metrics;
  const auto* gt = ds.ground_truth();
  if (mesh_and_evaluate && gt && gt->mesh && gt->mesh->num_vertices() > 0) {
    t0 = Clock::now();
    const auto observed = bank.surface_points(c.eval_observed_points, c.mapping.seed + 1);
    const ReconstructionMetrics r = evaluate_mesh_observed(out.mesh, *gt->mesh, c.metrics, observed);
    breakdown["evaluation"] = seconds_since(t0);
    r.write_summary(m);
    m["eval"] = r.to_json();
  }
  const auto& grid = out.mapping.field->grid();
  m["map_bytes"] = out.mapping.field->memory_bytes();
  m["map_grid_bytes"] = grid->total_memory_bytes();
  m["frames"] = n;
  m["rays"] = bank.num_rays();
  m["mesh_vertices"] = out.mesh.num_vertices();
  m["mesh_faces"] = out.mesh.num_faces();
  m["grid"] = grid->spec().to_json();
  m["mapping"] = {{"epochs", c.mapping.epochs},
                  {"initialisation", c.mapping.initialisation},
                  {"steps", out.mapping.steps},
                  {"samples", out.mapping.samples},
                  {"final_loss", out.mapping.epoch_loss.empty() ? Json(nullptr)
                                                                : Json(out.mapping.epoch_loss.back())},
                  {"history", out.mapping.history_json()},
                  {"timings_s", out.mapping.timings.to_json()},
                  {"seconds_per_epoch",
                   c.mapping.epochs > 0 ? out.mapping.timings.total_s / c.mapping.epochs : 0.0}};
  if (out.mapping.vl_grid) {
    t0 = Clock::now();
    VlField vl(out.mapping.vl_grid, out.mapping.vl_decoder);
    Json v = vl_similarity_metrics(vl->features_no_grad(features.held_out_points()), features.held_out_targets(),
                                   features.held_out_labels(), instance_category_names(ds));
    v["lifted_points"] = features.num_points();
    v["grid"] = out.mapping.vl_grid->spec().to_json();
    v["grid_bytes"] = out.mapping.vl_grid->total_memory_bytes();
    v["final_vl_loss"] = out.mapping.epoch_extra.empty() ? Json(nullptr) : Json(out.mapping.epoch_extra.back());
    m["vl"] = v;
    int64_t vl_decoder_bytes = 0;
    for (const auto& p : out.mapping.vl_decoder->parameters()) vl_decoder_bytes += p.numel() * int64_t(p.element_size());
    m["map_bytes"] = m["map_bytes"].get<int64_t>() + out.mapping.vl_grid->total_memory_bytes() + vl_decoder_bytes;
    breakdown["vl_evaluation"] = seconds_since(t0);
  }
  m["time_breakdown_s"] = breakdown;
  m["time_s"] = seconds_since(t_start);
  out.map.info = {{"dataset", ds.name()}, {"frames", n}, {"config", c.to_json()}};
  return out;
}

}  // namespace higs
