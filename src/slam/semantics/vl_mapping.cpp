#include "slam/semantics/vl_mapping.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "slam/semantics/vl_loss.h"

namespace higs {

VlMappingConfig VlMappingConfig::from_json(const Json& j, const std::string& path) {
  VlMappingConfig c;
  ConfigReader r(j, path);
  r.get("semantics", c.semantics);
  if (j.contains("levels")) {
    c.levels.clear();
    const Json& a = j.at("levels");
    if (!a.is_array()) throw Error("config key '" + r.key_path("levels") + "': expected array");
    for (size_t i = 0; i < a.size(); ++i) {
      c.levels.push_back(LevelSpec::from_json(a[i], r.key_path("levels") + "[" + std::to_string(i) + "]"));
    }
    Json ignored;
    r.get("levels", ignored);
  }
  r.get("allocation_distance_m", c.allocation_distance_m);
  r.get("points_per_frame", c.points_per_frame);
  r.get("weight", c.weight);
  r.get("learning_rate", c.learning_rate);
  r.get("optimiser", c.optimiser);
  r.get("holdout_fraction", c.holdout_fraction);
  r.section("lifting", c.lifting);
  r.section("init", c.init);
  r.finish();
  c.validate(path);
  return c;
}

Json VlMappingConfig::to_json() const {
  Json lv = Json::array();
  for (const auto& l : levels) lv.push_back(l.to_json());
  return {{"semantics", semantics},
          {"levels", lv},
          {"allocation_distance_m", allocation_distance_m},
          {"points_per_frame", points_per_frame},
          {"weight", weight},
          {"learning_rate", learning_rate},
          {"optimiser", optimiser},
          {"holdout_fraction", holdout_fraction},
          {"lifting", lifting.to_json()},
          {"init", init.to_json()}};
}

void VlMappingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(semantics == "auto" || semantics == "on" || semantics == "off", p + "semantics",
                 "must be \"auto\", \"on\" or \"off\"", semantics);
  config_require(!levels.empty(), p + "levels", "must name at least one level", Json::array());
  for (size_t i = 0; i < levels.size(); ++i) levels[i].validate(p + "levels[" + std::to_string(i) + "]");
  config_require(std::isfinite(allocation_distance_m) && allocation_distance_m >= 0,
                 p + "allocation_distance_m", "must be >= 0", allocation_distance_m);
  config_require(points_per_frame > 0, p + "points_per_frame", "must be > 0", points_per_frame);
  config_require(std::isfinite(weight) && weight > 0, p + "weight", "must be > 0", weight);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate", "must be > 0",
                 learning_rate);
  config_require(optimiser == "lazy_adam" || optimiser == "adam", p + "optimiser",
                 "must be \"lazy_adam\" or \"adam\"", optimiser);
  config_require(holdout_fraction >= 0 && holdout_fraction < 1, p + "holdout_fraction", "must be in [0, 1)",
                 holdout_fraction);
  lifting.validate(p + "lifting");
  init.validate(p + "init");
}

GridSpec vl_grid_spec(const GridSpec& sdf_spec, const VlMappingConfig& c) {
  GridSpec s = sdf_spec;
  s.levels = c.levels;
  s.validate("vl grid");
  return s;
}

HierarchicalGrid build_vl_grid(const GridSpec& spec, const torch::Tensor& points, const VlMappingConfig& c) {
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  HierarchicalGrid grid(spec, c.init);
  if (points.size(0) > 0) grid->allocate_near(points, c.allocation_distance_m);
  return grid;
}

Json vl_similarity_metrics(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& labels,
                           const std::map<int, std::string>& names) {
  check_tensor(labels, "labels", {pred.size(0)}, torch::kInt32);
  const auto cs = cosine_similarity_rows(pred.to(torch::kFloat64), target.to(torch::kFloat64));
  Json out = {{"points", cs.size(0)},
              {"mean_cos_sim", cs.size(0) > 0 ? Json(cs.mean().item<double>()) : Json(nullptr)}};
  std::map<std::string, std::pair<double, int64_t>> per;
  const auto l = labels.contiguous();
  const auto c = cs.contiguous();
  const int32_t* lp = l.data_ptr<int32_t>();
  const double* cp = c.data_ptr<double>();
  for (int64_t i = 0; i < c.size(0); ++i) {
    auto it = names.find(lp[i]);
    auto& e = per[it == names.end() ? std::string("unknown") : it->second];
    e.first += cp[i];
    e.second += 1;
  }
  Json pc = Json::object();
  for (const auto& [name, e] : per) pc[name] = {{"mean_cos_sim", e.first / double(e.second)}, {"points", e.second}};
  out["per_category"] = pc;
  return out;
}

}  // namespace higs
