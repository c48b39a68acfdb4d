#include "slam/baselines/mlp_mapper.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <vector>

#include "slam/sdf/observed_grid.h"

namespace higs {

MlpMappingConfig MlpMappingConfig::from_json(const Json& j, const std::string& path) {
  MlpMappingConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.get("learning_rate", c.learning_rate);
  r.get("weight_decay", c.weight_decay);
  r.get("observed_voxel_m", c.observed_voxel_m);
  r.section("bounds", c.bounds);
  r.section("mlp", c.mlp);
  r.finish();
  c.validate(path);
  return c;
}

Json MlpMappingConfig::to_json() const {
  Json j = {{"learning_rate", learning_rate},
            {"weight_decay", weight_decay},
            {"observed_voxel_m", observed_voxel_m},
            {"bounds", bounds.to_json()},
            {"mlp", mlp.to_json()}};
  write(j);
  return j;
}

void MlpMappingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  SdfFitSchedule::validate(path);
  config_require(std::isfinite(learning_rate) && learning_rate > 0, p + "learning_rate",
                 "must be > 0", learning_rate);
  config_require(std::isfinite(weight_decay) && weight_decay >= 0, p + "weight_decay",
                 "must be >= 0", weight_decay);
  config_require(std::isfinite(observed_voxel_m) && observed_voxel_m > 0, p + "observed_voxel_m",
                 "must be > 0", observed_voxel_m);
  bounds.validate(p + "bounds");
  mlp.validate(p + "mlp");
}

int64_t MlpMappingResult::parameter_bytes() const {
  int64_t bytes = 0;
  for (const auto& p : mlp->parameters()) bytes += p.numel() * int64_t(p.element_size());
  return bytes;
}

torch::Tensor MlpMappingResult::sdf_no_grad(const torch::Tensor& points, int64_t chunk) const {
  torch::NoGradGuard no_grad;
  IsdfMlp m = mlp;
  std::vector<torch::Tensor> parts;
  for (int64_t i = 0; i < points.size(0); i += chunk) {
    parts.push_back(m->forward(points.slice(0, i, std::min(points.size(0), i + chunk))));
  }
  return parts.empty() ? torch::zeros({0}, torch::kFloat32) : torch::cat(parts);
}

MlpMappingResult map_mlp(const RayBank& bank, const MlpMappingConfig& c) {
  c.validate("mlp_mapping");
  const auto t_start = std::chrono::steady_clock::now();
  MlpMappingResult out;
  out.bounds = build_grid_spec(bank.surface_points(c.bounds.max_points, c.seed), c.bounds);
  torch::manual_seed(c.seed);
  out.mlp = IsdfMlp(c.mlp, 0.5 * (out.bounds.bounds_min + out.bounds.bounds_max));
  out.mlp->train();
  ObservedGridBuilder observed(out.bounds, c.observed_voxel_m);
  torch::optim::AdamW opt(out.mlp->parameters(),
                          torch::optim::AdamWOptions(c.learning_rate).weight_decay(c.weight_decay));
  out.timings.setup_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  IsdfMlp mlp = out.mlp;
  const SdfPredictor predict = [mlp](const torch::Tensor& p) mutable { return mlp->forward(p); };
  fit_sdf(bank, predict, opt, c, observed, "mlp", out, out.timings);
  out.mlp->eval();
  out.observed = observed.build();
  out.timings.total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return out;
}

}  // namespace higs
