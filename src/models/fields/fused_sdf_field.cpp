#include "models/fields/fused_sdf_field.h"

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {

FusedSdfFieldImpl::FusedSdfFieldImpl(std::vector<SdfField> submaps, std::vector<HierarchicalGrid> observed)
    : submaps_(std::move(submaps)), observed_(std::move(observed)) {
  if (submaps_.empty()) throw Error("FusedSdfField: no submaps");
  if (observed_.size() != submaps_.size()) observed_.resize(submaps_.size(), HierarchicalGrid(nullptr));
  const int64_t width = submaps_[0]->grid()->spec().total_feature_dim();
  for (size_t s = 0; s < submaps_.size(); ++s) {
    if (submaps_[s]->grid()->spec().total_feature_dim() != width) {
      throw Error("FusedSdfField: submap " + std::to_string(s) + " has " +
                  std::to_string(submaps_[s]->grid()->spec().total_feature_dim()) +
                  " features per point, submap 0 has " + std::to_string(width));
    }
    register_module("submap" + std::to_string(s), submaps_[s]);
    if (observed_[s]) register_module("observed" + std::to_string(s), observed_[s]);
  }
}

torch::Tensor FusedSdfFieldImpl::to_submap(int s, const torch::Tensor& p) const {
  const Eigen::Matrix4d T = submaps_[size_t(s)]->T_world_submap().inverse();
  auto R = torch::empty({3, 3}, torch::kFloat64);
  auto t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  return torch::addmm(t.to(p.dtype()), p, R.to(p.dtype()).t());
}

torch::Tensor FusedSdfFieldImpl::inside_box(int s, const torch::Tensor& p) const {
  const GridSpec& spec = submaps_[size_t(s)]->grid()->spec();
  const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()}, torch::kFloat64)
                      .to(p.dtype());
  const auto hi = torch::tensor({spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()}, torch::kFloat64)
                      .to(p.dtype());
  return (p >= lo).all(1).logical_and((p <= hi).all(1));
}

torch::Tensor FusedSdfFieldImpl::observed_at(int s, const torch::Tensor& p) const {
  const auto& obs = observed_[size_t(s)];
  if (!obs) return inside_box(s, p);
  torch::NoGradGuard no_grad;
  return obs->query(p.detach()).squeeze(1) > 1.0 - 1e-4;
}

torch::Tensor FusedSdfFieldImpl::features(const torch::Tensor& points_world) {
  TORCH_CHECK(points_world.dim() == 2 && points_world.size(1) == 3,
              "FusedSdfField: points must be [N,3], got ", shape_string(points_world));
  if (submaps_.size() == 1) {
    return submaps_[0]->grid()->query(to_submap(0, points_world));
  }
  const size_t S = submaps_.size();
  std::vector<torch::Tensor> f(S), box(S), obs(S);
  torch::Tensor any_obs;
  for (size_t s = 0; s < S; ++s) {
    const auto p = to_submap(int(s), points_world);
    f[s] = submaps_[s]->grid()->query(p);
    box[s] = inside_box(int(s), p.detach());
    obs[s] = observed_at(int(s), p.detach()).logical_and(box[s]);
    any_obs = s == 0 ? obs[s] : any_obs.logical_or(obs[s]);
  }
  torch::Tensor num, den;
  for (size_t s = 0; s < S; ++s) {
    // Observed weights where some submap observed the point, box weights elsewhere.
    const auto w = torch::where(any_obs, obs[s], box[s]).to(f[s].dtype()).unsqueeze(1);
    num = s == 0 ? f[s] * w : num + f[s] * w;
    den = s == 0 ? w : den + w;
  }
  return num / den.clamp_min(1.0);
}

torch::Tensor FusedSdfFieldImpl::forward(const torch::Tensor& points_world) {
  if (submaps_.size() == 1) return submaps_[0]->forward(points_world);
  return decoder()->forward(features(points_world));
}

std::pair<torch::Tensor, torch::Tensor> FusedSdfFieldImpl::sdf_and_gradient(const torch::Tensor& points_world) {
  auto x = points_world.detach().clone().requires_grad_(true);
  auto sdf = forward(x);
  auto grad = torch::autograd::grad({sdf.sum()}, {x})[0];
  return {sdf.detach(), grad.detach()};
}

torch::Tensor FusedSdfFieldImpl::sdf_no_grad(const torch::Tensor& points_world, int64_t chunk) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < points_world.size(0); i += chunk) {
    out.push_back(forward(points_world.slice(0, i, std::min(i + chunk, points_world.size(0)))));
  }
  return out.empty() ? torch::zeros({0}, points_world.options()) : torch::cat(out);
}

torch::Tensor FusedSdfFieldImpl::inside_any(const torch::Tensor& points_world) const {
  torch::NoGradGuard no_grad;
  torch::Tensor any;
  for (size_t s = 0; s < submaps_.size(); ++s) {
    const auto m = inside_box(int(s), to_submap(int(s), points_world.detach()));
    any = s == 0 ? m : any.logical_or(m);
  }
  return any;
}

torch::Tensor FusedSdfFieldImpl::observed_any(const torch::Tensor& points_world) const {
  torch::NoGradGuard no_grad;
  torch::Tensor any;
  for (size_t s = 0; s < submaps_.size(); ++s) {
    const auto p = to_submap(int(s), points_world.detach());
    const auto m = observed_at(int(s), p).logical_and(inside_box(int(s), p));
    any = s == 0 ? m : any.logical_or(m);
  }
  return any;
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> FusedSdfFieldImpl::world_bounds() const {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& f : submaps_) {
    const GridSpec& spec = f->grid()->spec();
    const Eigen::Matrix4d& T = f->T_world_submap();
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 4) ? spec.bounds_max.x() : spec.bounds_min.x(),
                                   (c & 2) ? spec.bounds_max.y() : spec.bounds_min.y(),
                                   (c & 1) ? spec.bounds_max.z() : spec.bounds_min.z());
      const Eigen::Vector3d w = T.topLeftCorner<3, 3>() * corner + T.topRightCorner<3, 1>();
      lo = lo.cwiseMin(w);
      hi = hi.cwiseMax(w);
    }
  }
  return {lo, hi};
}

}  // namespace higs
