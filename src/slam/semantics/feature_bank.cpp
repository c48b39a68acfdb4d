#include "slam/semantics/feature_bank.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cmath>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

torch::Tensor bank_cat(const std::vector<torch::Tensor>& parts, std::initializer_list<int64_t> empty_shape,
                       torch::Dtype dtype) {
  std::vector<torch::Tensor> nonempty;
  for (const auto& p : parts) {
    if (p.numel() > 0) nonempty.push_back(p);
  }
  return nonempty.empty() ? torch::zeros(empty_shape, dtype) : torch::cat(nonempty);
}

}  // namespace

FeatureBank::FeatureBank(double holdout_fraction, uint64_t seed)
    : holdout_fraction_(holdout_fraction), seed_(seed) {
  if (!(holdout_fraction >= 0 && holdout_fraction < 1)) {
    throw Error("FeatureBank: holdout_fraction must be in [0, 1), got " + std::to_string(holdout_fraction));
  }
}

void FeatureBank::add_frame(const LiftedFeatures& l) {
  check_tensor(l.points, "lifted points", {-1, 3}, torch::kFloat32);
  check_tensor(l.features, "lifted features", {-1, -1}, torch::kFloat32);
  const int64_t n = l.points.size(0);
  const std::string where = "FeatureBank: frame " + std::to_string(num_frames());
  if (!l.feature_row.defined() || l.feature_row.dim() != 1 || l.feature_row.size(0) != n ||
      l.feature_row.scalar_type() != torch::kInt64 || !l.label.defined() || l.label.dim() != 1 ||
      l.label.size(0) != n) {
    throw Error(where + ": feature_row and label must have one entry per point (" + std::to_string(n) + ")");
  }
  if (n > 0 && (l.feature_row.min().item<int64_t>() < 0 || l.feature_row.max().item<int64_t>() >= l.features.size(0))) {
    throw Error(where + ": feature rows outside the frame's table of " + std::to_string(l.features.size(0)) + " rows");
  }
  if (n > 0 || l.features.size(0) > 0) {
    if (dim_ < 0) dim_ = l.features.size(1);
    if (l.features.size(1) != dim_) {
      throw Error("FeatureBank: frame " + std::to_string(num_frames()) + " has " +
                  std::to_string(l.features.size(1)) + "-d features, earlier frames " + std::to_string(dim_));
    }
  }
  // The held-out choice depends on the frame index and the seed only.
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed_ * 1000003ull + uint64_t(num_frames()));
  const auto held = torch::rand({n}, gen) < holdout_fraction_;
  const auto train = held.logical_not();
  const auto rows = l.feature_row + rows_;
  pending_points_.push_back(l.points.index({train}));
  pending_rows_.push_back(rows.index({train}));
  pending_held_points_.push_back(l.points.index({held}));
  pending_held_rows_.push_back(rows.index({held}));
  pending_held_labels_.push_back(l.label.index({held}));
  if (l.features.size(0) > 0) pending_features_.push_back(l.features);
  rows_ += l.features.size(0);
  count_.push_back(train.sum().item<int64_t>());
  dirty_ = true;
}

void FeatureBank::consolidate() const {
  if (!dirty_) return;
  const int64_t D = std::max<int64_t>(dim_, 0);
  points_ = bank_cat(pending_points_, {0, 3}, torch::kFloat32);
  rows_t_ = bank_cat(pending_rows_, {0}, torch::kInt64);
  features_ = bank_cat(pending_features_, {0, D}, torch::kFloat32);
  held_points_ = bank_cat(pending_held_points_, {0, 3}, torch::kFloat32);
  held_rows_ = bank_cat(pending_held_rows_, {0}, torch::kInt64);
  held_labels_ = bank_cat(pending_held_labels_, {0}, torch::kInt32);
  pending_points_ = {points_};
  pending_rows_ = {rows_t_};
  pending_features_ = {features_};
  pending_held_points_ = {held_points_};
  pending_held_rows_ = {held_rows_};
  pending_held_labels_ = {held_labels_};
  count_t_ = torch::tensor(count_, torch::kInt64);
  offset_ = count_t_.cumsum(0) - count_t_;
  dirty_ = false;
}

int64_t FeatureBank::num_points() const {
  consolidate();
  return points_.size(0);
}

int64_t FeatureBank::num_held_out() const {
  consolidate();
  return held_points_.size(0);
}

VlSamples FeatureBank::sample(const torch::Tensor& frame_ids, int64_t per_frame, at::Generator gen) const {
  consolidate();
  check_tensor(frame_ids, "frame_ids", {-1}, torch::kInt64);
  const auto counts = count_t_.index_select(0, frame_ids);
  const auto offsets = offset_.index_select(0, frame_ids);
  const auto c = counts.repeat_interleave(per_frame);
  const auto o = offsets.repeat_interleave(per_frame);
  const auto u = torch::rand({c.size(0)}, gen, torch::kFloat64);
  auto idx = o + (u * c.to(torch::kFloat64)).floor().to(torch::kInt64).minimum((c - 1).clamp_min(0));
  idx = idx.index({c > 0});
  const auto rows = rows_t_.index_select(0, idx);
  return {points_.index_select(0, idx), features_.index_select(0, rows), rows};
}

const torch::Tensor& FeatureBank::points() const {
  consolidate();
  return points_;
}

torch::Tensor FeatureBank::targets() const {
  consolidate();
  return features_.index_select(0, rows_t_);
}

const torch::Tensor& FeatureBank::feature_table() const {
  consolidate();
  return features_;
}

const torch::Tensor& FeatureBank::target_rows() const {
  consolidate();
  return rows_t_;
}

const torch::Tensor& FeatureBank::held_out_points() const {
  consolidate();
  return held_points_;
}

torch::Tensor FeatureBank::held_out_targets() const {
  consolidate();
  return features_.index_select(0, held_rows_);
}

const torch::Tensor& FeatureBank::held_out_labels() const {
  consolidate();
  return held_labels_;
}

}  // namespace higs
