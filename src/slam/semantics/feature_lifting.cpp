#include "slam/semantics/feature_lifting.h"

#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

std::string lifting_frame_name(const Frame& f) {
  return "frame " + std::to_string(f.index) + (f.source.empty() ? "" : " ('" + f.source + "')");
}

// Keeps at most `limit` entries per group, chosen at random: positions
// [N] int64 of the kept entries (groups: [N] int64 >= 0).
torch::Tensor lifting_subsample_groups(const torch::Tensor& groups, int64_t limit, at::Generator gen) {
  if (groups.numel() == 0) return torch::zeros({0}, torch::kInt64);
  const auto key = groups.to(torch::kFloat64) + torch::rand({groups.size(0)}, gen, torch::kFloat64) * 0.5;
  const auto order = std::get<1>(key.sort());
  const auto g = groups.index_select(0, order);
  // Rank of each sorted entry within its group: position - first position of the group.
  const auto pos = torch::arange(g.size(0), torch::kInt64);
  const auto is_start = torch::cat({torch::ones({1}, torch::kBool), g.slice(0, 1) != g.slice(0, 0, -1)});
  const auto start = std::get<0>(torch::where(is_start, pos, torch::zeros_like(pos)).cummax(0));
  return order.index({(pos - start) < limit});
}

}  // namespace

FeatureLiftingConfig FeatureLiftingConfig::from_json(const Json& j, const std::string& path) {
  FeatureLiftingConfig c;
  ConfigReader r(j, path);
  r.get("points_per_mask", c.points_per_mask);
  r.get("dense_points_per_frame", c.dense_points_per_frame);
  r.get("min_depth_m", c.min_depth_m);
  r.get("max_depth_m", c.max_depth_m);
  r.finish();
  c.validate(path);
  return c;
}

Json FeatureLiftingConfig::to_json() const {
  return {{"points_per_mask", points_per_mask},
          {"dense_points_per_frame", dense_points_per_frame},
          {"min_depth_m", min_depth_m},
          {"max_depth_m", max_depth_m}};
}

void FeatureLiftingConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? std::string() : path + ".";
  config_require(points_per_mask > 0, p + "points_per_mask", "must be > 0", points_per_mask);
  config_require(dense_points_per_frame > 0, p + "dense_points_per_frame", "must be > 0",
                 dense_points_per_frame);
  config_require(std::isfinite(min_depth_m) && min_depth_m >= 0, p + "min_depth_m", "must be >= 0",
                 min_depth_m);
  config_require(std::isfinite(max_depth_m) && max_depth_m > min_depth_m, p + "max_depth_m",
                 "must be > min_depth_m", max_depth_m);
}

bool frame_has_features(const Frame& f) {
  return (f.instance.defined() && f.instance_features.defined()) || f.features.defined();
}

void check_frame_features(const Frame& f) {
  if (!frame_has_features(f)) return;
  const std::string where = lifting_frame_name(f);
  if (!f.depth.defined()) throw Error(where + ": VL features need a depth image");
  const int64_t H = f.depth.size(0), W = f.depth.size(1);
  if (f.features.defined()) {
    if (f.features.dim() != 3 || f.features.size(0) != H || f.features.size(1) != W ||
        f.features.scalar_type() != torch::kFloat32) {
      throw Error(where + ": dense features must be [" + std::to_string(H) + "," + std::to_string(W) +
                  ",D] float32 like the depth image, got " + shape_string(f.features));
    }
    if (f.instance_features.defined()) {
      throw Error(where + ": carries both a dense feature map and per-mask tables; give one");
    }
    if (!torch::isfinite(f.features).all().item<bool>()) throw Error(where + ": the dense feature map holds NaN or inf");
    return;
  }
  if (f.instance.dim() != 2 || f.instance.size(0) != H || f.instance.size(1) != W ||
      f.instance.scalar_type() != torch::kInt32) {
    throw Error(where + ": the instance image must be [" + std::to_string(H) + "," + std::to_string(W) +
                "] int32 like the depth image, got " + shape_string(f.instance));
  }
  const auto& table = f.instance_features;
  if (table.dim() != 2 || table.scalar_type() != torch::kFloat32) {
    throw Error(where + ": instance_features must be [K,D] float32, got " + shape_string(table));
  }
  const int64_t K = table.size(0);
  if (f.instance.numel() > 0) {
    const int64_t lo = f.instance.min().item<int64_t>(), hi = f.instance.max().item<int64_t>();
    if (lo < -1 || hi >= K) {
      throw Error(where + ": the instance image names feature row " + std::to_string(lo < -1 ? lo : hi) +
                  " but the feature table has " + std::to_string(K) + " rows");
    }
  }
  if (K > 0 && !torch::isfinite(table).all().item<bool>()) {
    throw Error(where + ": instance_features hold NaN or inf");
  }
  if (!f.instance_ids.empty() && int64_t(f.instance_ids.size()) != K) {
    throw Error(where + ": " + std::to_string(f.instance_ids.size()) + " instance ids for " +
                std::to_string(K) + " feature rows");
  }
}

LiftedFeatures lift_frame_features(const Frame& f, const Eigen::Matrix4d& T, const FeatureLiftingConfig& c,
                                   at::Generator gen) {
  LiftedFeatures out;
  const int64_t D = f.features.defined() ? f.features.size(2)
                    : f.instance_features.defined() ? f.instance_features.size(1) : 0;
  out.points = torch::zeros({0, 3}, torch::kFloat32);
  out.feature_row = torch::zeros({0}, torch::kInt64);
  out.features = torch::zeros({0, D}, torch::kFloat32);
  out.label = torch::zeros({0}, torch::kInt32);
  if (f.sensor != SensorKind::kRgbd || !frame_has_features(f)) return out;

  torch::Tensor vu;
  auto cam = f.camera.unproject(f.depth, &vu);  // [P,3], pixels [P,2] (v,u)
  const auto d = cam.select(1, 2);
  const auto in_range = (d > c.min_depth_m) & (d <= c.max_depth_m);
  cam = cam.index({in_range});
  vu = vu.index({in_range});
  const auto flat = vu.select(1, 0) * f.depth.size(1) + vu.select(1, 1);

  torch::Tensor keep, row;
  if (f.features.defined()) {
    keep = lifting_subsample_groups(torch::zeros({flat.size(0)}, torch::kInt64), c.dense_points_per_frame, gen);
    out.features = f.features.reshape({-1, D}).index_select(0, flat.index_select(0, keep)).contiguous();
    row = torch::arange(keep.size(0), torch::kInt64);
  } else {
    const auto inst = f.instance.reshape({-1}).index_select(0, flat).to(torch::kInt64);
    const auto masked = (inst >= 0).nonzero().squeeze(1);
    keep = masked.index_select(0, lifting_subsample_groups(inst.index_select(0, masked), c.points_per_mask, gen));
    row = inst.index_select(0, keep);
    out.features = f.instance_features.contiguous();
    if (!f.instance_ids.empty()) {
      const auto ids = torch::tensor(std::vector<int32_t>(f.instance_ids.begin(), f.instance_ids.end()), torch::kInt32);
      out.label = ids.index_select(0, row);
    }
  }
  auto R = torch::empty({3, 3}, torch::kFloat32);
  auto t = torch::empty({3}, torch::kFloat32);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = float(T(i, j));
    t[i] = float(T(i, 3));
  }
  out.points = torch::addmm(t, cam.index_select(0, keep), R.t());
  out.feature_row = row;
  if (out.label.size(0) != row.size(0)) out.label = torch::full({row.size(0)}, -1, torch::kInt32);
  return out;
}

}  // namespace higs
