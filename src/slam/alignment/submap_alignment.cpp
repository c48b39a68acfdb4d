#include "slam/alignment/submap_alignment.h"

#include <torch/optim/adam.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"
#include "core/geometry/lie.h"
#include "core/grid/grid_query.h"
#include "core/map/map_file.h"

namespace higs {
SubmapAlignment::SubmapAlignment(const SdfMap& map, const SubmapAlignmentConfig& c) : map_(map), c_(c) {
  check_alignable(map);
  std::vector<Eigen::Matrix4d> T;
  for (const auto& s : map.submaps) T.push_back(s.field->T_world_submap());
  T_hat_ = to_tensor(T);
  eps_ = torch::zeros({map.num_submaps() - 1, 6}, torch::kFloat64).requires_grad_(true);
  for (const auto& s : map.submaps) {
    std::vector<torch::Tensor> f;
    for (const auto& t : s.field->grid()->features()) f.push_back(t.detach());
    features_.push_back(std::move(f));
    vertices_.emplace_back(size_t(s.field->grid()->num_levels()));
  }
}

torch::Tensor SubmapAlignment::poses_tensor(const torch::Tensor& eps) const {
  return corrected_pose(T_hat_, torch::cat({torch::zeros({1, 6}, torch::kFloat64), eps}));
}

std::vector<Eigen::Matrix4d> SubmapAlignment::poses() const {
  torch::NoGradGuard no_grad;
  return to_eigen_matrix4_batch(poses_tensor(eps_));
}

void SubmapAlignment::begin_stage(const AlignmentStage& stage) {
  torch::NoGradGuard no_grad;
  stage_ = stage;
  terms_.clear();
  const auto T = poses();
  for (const auto& pair : overlapping_pairs(map_, T)) {
    const SdfSubmap& v = map_.submaps[size_t(pair.target)];
    const int level = stage.latent ? stage.level : map_.submaps[size_t(pair.source)].field->grid()->num_levels() - 1;
    torch::Tensor z = vertices(pair.source, level);
    if (!stage.latent) z = z.index({sdf(pair.source, z).abs() < c_.sdf_band_m});
    const auto M = to_tensor(Eigen::Matrix4d(T[size_t(pair.target)].inverse() * T[size_t(pair.source)]));
    z = z.index({observed_by(v, transform_points(M, z), c_.overlap_margin_m)});
    z = subsample_rows(z, c_.max_points_per_pair,
                       c_.seed + 1000003ULL * uint64_t(pair.source) + 7919ULL * uint64_t(pair.target));
    if (z.size(0) == 0) continue;
    auto values = stage.latent ? latent(pair.source, z, stage.level) : sdf(pair.source, z);
    terms_.push_back({pair.source, pair.target, z, values});
  }
}

torch::Tensor SubmapAlignment::cost(const torch::Tensor& eps) const {
  auto total = torch::zeros({}, torch::kFloat64);
  if (terms_.empty()) return total;
  const auto T = poses_tensor(eps);
  const auto T_inv = se3_inverse(T);
  for (const auto& t : terms_) {
    const auto p = transform_points(T_inv[t.target].mm(T[t.source]), t.z);
    const auto d = stage_.latent ? feature_distance(latent(t.target, p, stage_.level), t.values)
                                 : (sdf(t.target, p) - t.values).square();
    total = total + d.mean().to(torch::kFloat64);
  }
  return total;
}

AlignmentStageRecord SubmapAlignment::run_stage(const AlignmentStage& stage, int iterations, double lr,
                                                const std::string& name) {
  AlignmentStageRecord rec;
  rec.name = name;
  rec.iterations = iterations;
  rec.learning_rate = lr;
  const auto t0 = Clock::now();
  begin_stage(stage);
  for (const auto& t : terms_) rec.points += t.z.size(0);
  rec.pairs = int(terms_.size());
  torch::optim::Adam adam({eps_}, torch::optim::AdamOptions(lr));
  for (int it = 0;; ++it) {
    if (it == iterations || terms_.empty()) {
      torch::NoGradGuard no_grad;
      rec.cost.push_back(cost(eps_).item<double>());
      rec.trust_cost.push_back(trust_region_cost(eps_, c_.trust_region).item<double>());
      break;
    }
    const auto data = cost(eps_);
    const auto trust = trust_region_cost(eps_, c_.trust_region);
    rec.cost.push_back(data.item<double>());
    rec.trust_cost.push_back(trust.item<double>());
    set_decayed_adam_step(adam, lr, c_.final_lr_factor, it, iterations);
    // Only eps needs a gradient: grad() leaves the decoder's parameters alone.
    eps_.mutable_grad() = torch::autograd::grad({data + trust}, {eps_})[0];
    adam.step();
  }
  rec.time_s = seconds_since(t0);
  return rec;
}

torch::Tensor SubmapAlignment::feature_distance(const torch::Tensor& f, const torch::Tensor& g) const {
  if (c_.feature_distance == "cosine") return 1.0 - torch::cosine_similarity(f, g, 1, 1e-8);
  return (f - g).square().sum(1);
}

torch::Tensor SubmapAlignment::latent(int s, const torch::Tensor& p, int level) const {
  const auto& grid = map_.submaps[size_t(s)].field->grid();
  const GridSpec& spec = grid->spec();
  std::vector<bool> enabled(size_t(spec.num_levels()), false);
  for (int l = 0; l <= level; ++l) enabled[size_t(l)] = true;
  const auto& f = features_[size_t(s)];
  const auto q = grid_query(p.to(f.front().scalar_type()), spec, f, grid->indices(), enabled);
  return q.slice(1, 0, spec.feature_offset(level) + spec.levels[size_t(level)].feature_dim);
}

torch::Tensor SubmapAlignment::sdf(int s, const torch::Tensor& p) const {
  const auto& field = map_.submaps[size_t(s)].field.ptr();
  const auto& f = features_[size_t(s)];
  return field->decoder()->forward(
      grid_query(p.to(f.front().scalar_type()), field->grid()->spec(), f, field->grid()->indices()));
}

const torch::Tensor& SubmapAlignment::vertices(int s, int level) {
  auto& slot = vertices_[size_t(s)][size_t(level)];
  if (!slot.defined()) slot = observed_level_vertices(map_.submaps[size_t(s)], level);
  return slot;
}

namespace {

Json alignment_pose_json(const Eigen::Matrix4d& T) {
  Json rows = Json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({T(i, 0), T(i, 1), T(i, 2), T(i, 3)});
  return rows;
}

}  // namespace

SubmapAlignmentConfig SubmapAlignmentConfig::from_json(const Json& j, const std::string& path) {
  SubmapAlignmentConfig c;
  ConfigReader r(j, path);
  r.get("levels", c.levels);
  r.get("level_iterations", c.level_iterations);
  r.get("level_learning_rates", c.level_learning_rates);
  r.get("final_stage", c.final_stage);
  r.get("final_iterations", c.final_iterations);
  r.get("final_learning_rate", c.final_learning_rate);
  r.get("feature_distance", c.feature_distance);
  r.get("final_lr_factor", c.final_lr_factor);
  r.section("trust_region", c.trust_region);
  r.get("overlap_margin_m", c.overlap_margin_m);
  r.get("sdf_band_m", c.sdf_band_m);
  r.get("max_points_per_pair", c.max_points_per_pair);
  r.get("seed", c.seed);
  r.finish();
  c.validate(path);
  return c;
}

Json SubmapAlignmentConfig::to_json() const {
  return {{"levels", levels},
          {"level_iterations", level_iterations},
          {"level_learning_rates", level_learning_rates},
          {"final_stage", final_stage},
          {"final_iterations", final_iterations},
          {"final_learning_rate", final_learning_rate},
          {"feature_distance", feature_distance},
          {"final_lr_factor", final_lr_factor},
          {"trust_region", trust_region.to_json()},
          {"overlap_margin_m", overlap_margin_m},
          {"sdf_band_m", sdf_band_m},
          {"max_points_per_pair", max_points_per_pair},
          {"seed", seed}};
}

void SubmapAlignmentConfig::validate(const std::string& path) const {
  config_require(level_iterations.size() == levels.size(), config_key_path(path, "level_iterations"),
                 "needs one entry per level (" + std::to_string(levels.size()) + ")",
                 Json(level_iterations));
  config_require(level_learning_rates.size() == levels.size(), config_key_path(path, "level_learning_rates"),
                 "needs one entry per level (" + std::to_string(levels.size()) + ")",
                 Json(level_learning_rates));
  for (size_t i = 0; i < levels.size(); ++i) {
    config_require(levels[i] >= 1 && (i == 0 || levels[i] > levels[i - 1]), config_key_path(path, "levels"),
                   "must be increasing 1-based levels (1 = coarse)", Json(levels));
    config_require(level_iterations[i] >= 0, config_key_path(path, "level_iterations"), "must be >= 0",
                   level_iterations[i]);
    config_require(std::isfinite(level_learning_rates[i]) && level_learning_rates[i] > 0,
                   config_key_path(path, "level_learning_rates"), "must be > 0", level_learning_rates[i]);
  }
  config_require(final_stage == "sdf" || final_stage == "none", config_key_path(path, "final_stage"),
                 "must be \"sdf\" or \"none\"", final_stage);
  config_require(final_iterations >= 0, config_key_path(path, "final_iterations"), "must be >= 0",
                 final_iterations);
  config_require(std::isfinite(final_learning_rate) && final_learning_rate > 0,
                 config_key_path(path, "final_learning_rate"), "must be > 0", final_learning_rate);
  config_require(feature_distance == "l2" || feature_distance == "cosine",
                 config_key_path(path, "feature_distance"), "must be \"l2\" or \"cosine\"", feature_distance);
  config_require(std::isfinite(final_lr_factor) && final_lr_factor > 0 && final_lr_factor <= 1,
                 config_key_path(path, "final_lr_factor"), "must be in (0, 1]", final_lr_factor);
  trust_region.validate(config_key_path(path, "trust_region"));
  config_require(std::isfinite(overlap_margin_m) && overlap_margin_m >= 0,
                 config_key_path(path, "overlap_margin_m"), "must be >= 0", overlap_margin_m);
  config_require(std::isfinite(sdf_band_m) && sdf_band_m > 0, config_key_path(path, "sdf_band_m"),
                 "must be > 0", sdf_band_m);
  config_require(max_points_per_pair >= 0, config_key_path(path, "max_points_per_pair"), "must be >= 0",
                 max_points_per_pair);
}

int SubmapAlignmentConfig::total_iterations() const {
  int n = final_stage == "sdf" ? final_iterations : 0;
  for (int k : level_iterations) n += k;
  return n;
}

Json AlignmentStageRecord::to_json() const {
  return {{"name", name},   {"iterations", iterations}, {"learning_rate", learning_rate},
          {"time_s", time_s}, {"pairs", pairs},         {"points", points},
          {"cost", cost},   {"trust_cost", trust_cost}};
}

Json SubmapAlignmentResult::to_json() const {
  Json j = {{"time_s", time_s}, {"stages", Json::array()}, {"submaps", Json::array()},
            {"pairs", Json::array()}};
  for (const auto& s : stages) j["stages"].push_back(s.to_json());
  for (const auto& p : pairs) j["pairs"].push_back({p.source, p.target});
  for (size_t i = 0; i < aligned.size(); ++i) {
    const PoseChange d = pose_change(initial[i], aligned[i]);
    j["submaps"].push_back({{"index", i},
                            {"T_world_submap_initial", alignment_pose_json(initial[i])},
                            {"T_world_submap", alignment_pose_json(aligned[i])},
                            {"correction_deg", d.rotation_deg},
                            {"correction_m", d.translation_m}});
  }
  return j;
}

void check_alignable(const SdfMap& map) {
  if (map.empty()) throw Error("submap alignment: the map has no submaps");
  const auto& first = map.submaps.front().field;
  std::string first_hash;
  for (int s = 1; s < map.num_submaps(); ++s) {
    const auto& f = map.submaps[size_t(s)].field;
    if (f->decoder().ptr() != first->decoder().ptr()) {
      if (first_hash.empty()) first_hash = module_content_hash(*first->decoder());
      const std::string h = module_content_hash(*f->decoder());
      if (h != first_hash) {
        throw Error("submap alignment: submaps 0 and " + std::to_string(s) +
                    " use different SDF decoders (content hashes " + first_hash + " and " + h +
                    "); alignment compares their features, so all submaps need the one decoder");
      }
    }
    const GridSpec& a = first->grid()->spec();
    const GridSpec& b = f->grid()->spec();
    bool same = a.num_levels() == b.num_levels();
    for (int l = 0; same && l < a.num_levels(); ++l) {
      same = a.levels[size_t(l)].feature_dim == b.levels[size_t(l)].feature_dim &&
             a.levels[size_t(l)].voxel_size_m == b.levels[size_t(l)].voxel_size_m;
    }
    if (!same) {
      throw Error("submap alignment: submaps 0 and " + std::to_string(s) +
                  " have grids of different levels (voxel sizes or feature widths)");
    }
  }
}

SubmapAlignmentResult align_submaps(const SdfMap& map, const SubmapAlignmentConfig& c) {
  c.validate("align");
  check_alignable(map);
  const int num_levels = map.submaps.front().field->grid()->num_levels();
  for (int l : c.levels) {
    if (l > num_levels) {
      throw Error("submap alignment: level " + std::to_string(l) + " asked for, the grids have " +
                  std::to_string(num_levels) + " levels");
    }
  }
  const auto t0 = Clock::now();
  SubmapAlignmentResult r;
  for (const auto& s : map.submaps) r.initial.push_back(s.field->T_world_submap());
  r.aligned = r.initial;
  if (map.num_submaps() < 2) return r;
  r.pairs = overlapping_pairs(map, r.initial);
  SubmapAlignment problem(map, c);
  for (size_t i = 0; i < c.levels.size(); ++i) {
    if (c.level_iterations[i] == 0) continue;
    r.stages.push_back(problem.run_stage({true, c.levels[i] - 1}, c.level_iterations[i],
                                         c.level_learning_rates[i], "latent l=" + std::to_string(c.levels[i])));
  }
  if (c.final_stage == "sdf" && c.final_iterations > 0) {
    r.stages.push_back(problem.run_stage({false, 0}, c.final_iterations, c.final_learning_rate, "sdf"));
  }
  r.aligned = problem.poses();
  r.time_s = seconds_since(t0);
  return r;
}

SdfMap with_submap_poses(const SdfMap& map, const std::vector<Eigen::Matrix4d>& T_world_submap) {
  if (T_world_submap.size() != map.submaps.size()) {
    throw Error("with_submap_poses: " + std::to_string(T_world_submap.size()) + " poses for " +
                std::to_string(map.submaps.size()) + " submaps");
  }
  SdfMap out;
  out.info = map.info;
  out.vl_decoder_hash = map.vl_decoder_hash;  // VL grids move with their submaps
  for (size_t s = 0; s < map.submaps.size(); ++s) {
    const auto& f = map.submaps[s].field;
    out.submaps.push_back({SdfField(f->grid(), f->decoder(), T_world_submap[s]), map.submaps[s].observed,
                           map.submaps[s].vl});
  }
  return out;
}

PoseChange pose_change(const Eigen::Matrix4d& from, const Eigen::Matrix4d& to) {
  const Eigen::Matrix3d dR = from.topLeftCorner<3, 3>().transpose() * to.topLeftCorner<3, 3>();
  PoseChange d;
  d.rotation_deg = Eigen::AngleAxisd(dR).angle() * 180.0 / M_PI;
  d.translation_m = (to.topRightCorner<3, 1>() - from.topRightCorner<3, 1>()).norm();
  return d;
}

}  // namespace higs
