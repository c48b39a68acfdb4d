#include "core/grid/grid_spec.h"

#include <cmath>

namespace higs {
namespace {

// Guards ceil() against extents that are an exact multiple of the voxel size
// up to rounding (10 / 0.1 = 100.00000000000001 must give 100 cells).
constexpr double kCellRoundingTolerance = 1e-9;
// Refuse grids whose index arithmetic would overflow int32 lookups.
constexpr int64_t kMaxVerticesPerLevel = int64_t{1} << 31;

Json vec_to_json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Eigen::Vector3d vec_from_json(const std::vector<double>& v, const std::string& path) {
  config_require(v.size() == 3, path, "expected 3 numbers [x, y, z]", Json(v));
  return {v[0], v[1], v[2]};
}

}  // namespace

LevelSpec LevelSpec::from_json(const Json& j, const std::string& path) {
  LevelSpec s;
  ConfigReader r(j, path);
  r.get("voxel_size_m", s.voxel_size_m);
  r.get("feature_dim", s.feature_dim);
  r.get("sparse", s.sparse);
  r.finish();
  s.validate(path);
  return s;
}

Json LevelSpec::to_json() const {
  return {{"voxel_size_m", voxel_size_m}, {"feature_dim", feature_dim}, {"sparse", sparse}};
}

void LevelSpec::validate(const std::string& path) const {
  config_require(std::isfinite(voxel_size_m) && voxel_size_m > 0.0, path + ".voxel_size_m",
                 "must be a positive number of metres", voxel_size_m);
  config_require(feature_dim > 0, path + ".feature_dim", "must be positive", feature_dim);
}

GridSpec GridSpec::from_json(const Json& j, const std::string& path) {
  GridSpec s;
  ConfigReader r(j, path);
  std::vector<double> lo{s.bounds_min.x(), s.bounds_min.y(), s.bounds_min.z()};
  std::vector<double> hi{s.bounds_max.x(), s.bounds_max.y(), s.bounds_max.z()};
  r.get("bounds_min", lo);
  r.get("bounds_max", hi);
  s.bounds_min = vec_from_json(lo, r.key_path("bounds_min"));
  s.bounds_max = vec_from_json(hi, r.key_path("bounds_max"));
  std::vector<Json> levels;
  r.get("levels", levels);
  if (j.is_object() && j.contains("levels")) {
    s.levels.clear();
    for (size_t i = 0; i < levels.size(); ++i) {
      s.levels.push_back(
          LevelSpec::from_json(levels[i], r.key_path("levels") + "[" + std::to_string(i) + "]"));
    }
  }
  r.finish();
  s.validate(path);
  return s;
}

Json GridSpec::to_json() const {
  Json levels_j = Json::array();
  for (const auto& l : levels) levels_j.push_back(l.to_json());
  return {{"bounds_min", vec_to_json(bounds_min)},
          {"bounds_max", vec_to_json(bounds_max)},
          {"levels", levels_j}};
}

void GridSpec::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(bounds_min.allFinite(), p + "bounds_min", "must be finite", vec_to_json(bounds_min));
  config_require(bounds_max.allFinite(), p + "bounds_max", "must be finite", vec_to_json(bounds_max));
  config_require((bounds_max.array() > bounds_min.array()).all(), p + "bounds_max",
                 "must exceed bounds_min " + vec_to_json(bounds_min).dump() + " on every axis",
                 vec_to_json(bounds_max));
  config_require(!levels.empty(), p + "levels", "needs at least one level", to_json()["levels"]);
  for (size_t i = 0; i < levels.size(); ++i) {
    const std::string lp = p + "levels[" + std::to_string(i) + "]";
    levels[i].validate(lp);
    const auto res = resolution(static_cast<int>(i));
    const double vertices = double(res[0]) * double(res[1]) * double(res[2]);
    config_require(vertices < double(kMaxVerticesPerLevel), lp + ".voxel_size_m",
                   "gives more than 2^31 vertices over the bounds", levels[i].voxel_size_m);
  }
}

std::array<int64_t, 3> GridSpec::resolution(int level) const {
  const double voxel = levels.at(level).voxel_size_m;
  std::array<int64_t, 3> r{};
  for (int a = 0; a < 3; ++a) {
    const double cells = (bounds_max[a] - bounds_min[a]) / voxel;
    r[a] = static_cast<int64_t>(std::ceil(cells - kCellRoundingTolerance)) + 1;
    if (r[a] < 2) r[a] = 2;  // at least one full cell per axis
  }
  return r;
}

int64_t GridSpec::num_vertices(int level) const {
  const auto r = resolution(level);
  return r[0] * r[1] * r[2];
}

int64_t GridSpec::total_feature_dim() const {
  int64_t d = 0;
  for (const auto& l : levels) d += l.feature_dim;
  return d;
}

int64_t GridSpec::feature_offset(int level) const {
  int64_t d = 0;
  for (int l = 0; l < level; ++l) d += levels.at(l).feature_dim;
  return d;
}

Eigen::Vector3d GridSpec::vertex_position(int level, int64_t i, int64_t j, int64_t k) const {
  const double v = levels.at(level).voxel_size_m;
  return bounds_min + v * Eigen::Vector3d(double(i), double(j), double(k));
}

bool GridSpec::operator==(const GridSpec& o) const {
  return bounds_min == o.bounds_min && bounds_max == o.bounds_max && levels == o.levels;
}

GridSpec GridSpec::default_sdf(const Eigen::Vector3d& bounds_min,
                               const Eigen::Vector3d& bounds_max) {
  GridSpec s;
  s.bounds_min = bounds_min;
  s.bounds_max = bounds_max;
  s.levels = {{0.5, 4, false}, {0.1, 4, false}};
  return s;
}

GridSpec GridSpec::default_vl(const Eigen::Vector3d& bounds_min,
                              const Eigen::Vector3d& bounds_max) {
  GridSpec s;
  s.bounds_min = bounds_min;
  s.bounds_max = bounds_max;
  s.levels = {{0.5, 64, true}, {0.1, 64, true}};
  return s;
}

}  // namespace higs
