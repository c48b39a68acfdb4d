// The lifted VL points of a set of frames (feature_lifting.h), gathered once
// so that drawing the VL samples of a batch of frames is a few tensor ops,
// the way RayBank serves depth rays. About holdout_fraction of every frame's
// points (a seeded coin flip per point) is held out from mapping: the metrics compare the decoded field
// against them (the cos-sim columns of the paper's Table 7).
#pragma once
#include <torch/types.h>

#include <ATen/core/Generator.h>

#include <vector>

#include "slam/semantics/feature_lifting.h"

namespace higs {

struct VlSamples {
  torch::Tensor points;   // [M,3] float32, world
  torch::Tensor targets;  // [M,D] float32
  torch::Tensor rows;     // [M] int64: targets = FeatureBank::feature_table()[rows]
};

class FeatureBank {
 public:
  // holdout_fraction in [0,1): the share of each frame's points kept out of
  // sample(); seed fixes which.
  explicit FeatureBank(double holdout_fraction = 0.0, uint64_t seed = 0);

  // Appends the lifted points of the next frame (frame k = num_frames()
  // before the call; the same order as the frames' RayBank). A frame without
  // points is kept with zero points. All frames must share the feature width.
  void add_frame(const LiftedFeatures& lifted);

  int64_t num_frames() const { return int64_t(count_.size()); }
  int64_t feature_dim() const { return dim_; }
  int64_t num_points() const;           // mapping points, all frames
  int64_t num_held_out() const;

  // per_frame points (drawn with replacement) from each of the frames
  // `frame_ids` ([B] int64); frames without points give none.
  VlSamples sample(const torch::Tensor& frame_ids, int64_t per_frame, at::Generator generator) const;
  // Every mapping point (e.g. to allocate the VL grid around), [N,3].
  const torch::Tensor& points() const;
  // Targets of every mapping point, [N,D] (materialised on demand).
  torch::Tensor targets() const;
  // The same without expanding them: targets() = feature_table()[target_rows()],
  // one table row per mask (or per pixel of a dense feature map), rows [N] int64.
  const torch::Tensor& feature_table() const;
  const torch::Tensor& target_rows() const;
  // The held-out points, their targets [H,D] and labels [H] int32.
  const torch::Tensor& held_out_points() const;
  torch::Tensor held_out_targets() const;
  const torch::Tensor& held_out_labels() const;

 private:
  void consolidate() const;

  double holdout_fraction_;
  uint64_t seed_;
  int64_t dim_ = -1;
  int64_t rows_ = 0;  // feature rows so far
  std::vector<int64_t> count_;
  mutable std::vector<torch::Tensor> pending_points_, pending_rows_, pending_features_;
  mutable std::vector<torch::Tensor> pending_held_points_, pending_held_rows_, pending_held_labels_;
  mutable torch::Tensor points_, rows_t_, offset_, count_t_, features_;
  mutable torch::Tensor held_points_, held_rows_, held_labels_;
  mutable bool dirty_ = true;
};

}  // namespace higs
