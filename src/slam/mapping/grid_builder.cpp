#include "slam/mapping/grid_builder.h"

#include <cmath>
#include <cstdio>

#include "core/base/error.h"
#include "core/base/memory_budget.h"
#include "core/base/tensor_check.h"

namespace higs {

GridBuilderConfig GridBuilderConfig::from_json(const Json& j, const std::string& path) {
  GridBuilderConfig c;
  ConfigReader r(j, path);
  r.get("margin_m", c.margin_m);
  std::vector<Json> levels;
  r.get("levels", levels);
  if (j.is_object() && j.contains("levels")) {
    c.levels.clear();
    for (size_t i = 0; i < levels.size(); ++i) {
      c.levels.push_back(
          LevelSpec::from_json(levels[i], r.key_path("levels") + "[" + std::to_string(i) + "]"));
    }
  }
  r.get("max_points", c.max_points);
  r.get("max_extent_m", c.max_extent_m);
  r.get("sparse_distance_m", c.sparse_distance_m);
  r.get("sparse_points", c.sparse_points);
  r.finish();
  c.validate(path);
  return c;
}

Json GridBuilderConfig::to_json() const {
  Json lv = Json::array();
  for (const auto& l : levels) lv.push_back(l.to_json());
  return {{"margin_m", margin_m}, {"levels", lv}, {"max_points", max_points},
          {"max_extent_m", max_extent_m}, {"sparse_distance_m", sparse_distance_m},
          {"sparse_points", sparse_points}};
}

void GridBuilderConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(std::isfinite(margin_m) && margin_m >= 0, p + "margin_m", "must be >= 0", margin_m);
  config_require(!levels.empty(), p + "levels", "needs at least one level", Json::array());
  for (size_t i = 0; i < levels.size(); ++i) levels[i].validate(p + "levels[" + std::to_string(i) + "]");
  config_require(max_points > 0, p + "max_points", "must be > 0", max_points);
  config_require(std::isfinite(max_extent_m) && max_extent_m > 0, p + "max_extent_m",
                 "must be > 0", max_extent_m);
  config_require(std::isfinite(sparse_distance_m) && sparse_distance_m >= 0, p + "sparse_distance_m",
                 "must be >= 0", sparse_distance_m);
  config_require(sparse_points > 0, p + "sparse_points", "must be > 0", sparse_points);
}

GridSpec build_grid_spec(const torch::Tensor& points_in, const GridBuilderConfig& c) {
  check_tensor(points_in, "points", {-1, 3});
  if (points_in.size(0) == 0) throw Error("build_grid_spec: no observed points (empty depth?)");
  auto points = points_in.to(torch::kFloat64);
  if (points.size(0) > c.max_points) {
    points = points.index_select(0, torch::linspace(0, points.size(0) - 1, c.max_points)
                                        .to(torch::kInt64));
  }
  const auto finite = points.isfinite().all(1);
  points = points.index_select(0, finite.nonzero().squeeze(1));
  if (points.size(0) == 0) throw Error("build_grid_spec: no finite observed points");
  const auto lo = std::get<0>(points.min(0));
  const auto hi = std::get<0>(points.max(0));
  double coarse = 0;
  for (const auto& l : c.levels) coarse = std::max(coarse, l.voxel_size_m);
  GridSpec spec;
  spec.levels = c.levels;
  for (int i = 0; i < 3; ++i) {
    const double a = lo[i].item<double>() - c.margin_m;
    const double b = hi[i].item<double>() + c.margin_m;
    spec.bounds_min[i] = std::floor(a / coarse) * coarse;
    spec.bounds_max[i] = std::ceil(b / coarse) * coarse;
    if (spec.bounds_max[i] - spec.bounds_min[i] > c.max_extent_m) {
      throw Error("build_grid_spec: the observed points span " +
                  std::to_string(spec.bounds_max[i] - spec.bounds_min[i]) + " m along axis " +
                  std::to_string(i) + ", more than grid.max_extent_m = " +
                  std::to_string(c.max_extent_m) + " (bad depth or poses?)");
    }
    if (spec.bounds_max[i] <= spec.bounds_min[i]) spec.bounds_max[i] = spec.bounds_min[i] + coarse;
  }
  spec.validate("grid");
  // Dense levels hold every vertex: features, their gradient and Adam's two
  // moments (4 floats per feature) before the first step; sparse levels an
  // int32 lookup entry per vertex (their rows depend on the surface).
  double bytes = 0;
  std::string finest;
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto& level = spec.levels[l];
    bytes += double(spec.num_vertices(l)) *
             (level.sparse ? double(sizeof(int32_t)) : level.feature_dim * 4.0 * sizeof(float));
    finest = "grid.levels[" + std::to_string(l) + "].voxel_size_m = " + std::to_string(level.voxel_size_m);
  }
  if (!finest.empty()) {
    const Eigen::Vector3d e = spec.bounds_max - spec.bounds_min;
    char box[96];
    std::snprintf(box, sizeof(box), "levels over a %.1f x %.1f x %.1f m box with the optimiser state",
                  e.x(), e.y(), e.z());
    require_memory(bytes, "the grid (" + finest + ")", box);
  }
  return spec;
}

}  // namespace higs
