// Internal to the grid query op (grid_query.cpp and its device kernels): the
// per-level geometry the kernels need, flattened from a GridSpec, and the
// kernel entry points per device. Not part of the public API.
#pragma once
#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "core/grid/grid_spec.h"

namespace higs::grid_query_detail {

struct LevelLayout {
  double voxel_size_m = 0.0;
  int64_t res[3] = {0, 0, 0};  // vertices per axis [X, Y, Z]
  int64_t feature_dim = 0;
  int64_t out_offset = 0;  // first column of this level in the query result
  bool sparse = false;
  bool enabled = true;
};

struct QueryLayout {
  double bounds_min[3] = {0, 0, 0};
  double bounds_max[3] = {0, 0, 0};
  std::vector<LevelLayout> levels;
  int64_t total_dim = 0;

  // `enabled` empty = every level on.
  static QueryLayout from_spec(const GridSpec& spec, const std::vector<bool>& enabled);
  // Round trip through a flat list of doubles (all integers here are < 2^53), so
  // the layout can sit in an autograd context's saved_data.
  std::vector<double> pack() const;
  static QueryLayout unpack(const std::vector<double>& packed);
};

// What a forward pass found per point and level, kept for a backward that
// needs no point gradient (mapping): rows[l] [N,8] int32, the feature rows of
// the cell's corners (-1 = no feature, outside the bounds or level disabled),
// and weights[l] [N,8] in the features' dtype, the trilinear weights. Levels
// that were not recorded hold undefined tensors.
struct CornerRecords {
  std::vector<torch::Tensor> rows;
  std::vector<torch::Tensor> weights;
};

// Forward: points [N,3], features[l] [N_l, d_l], index[l] [X,Y,Z] int32 for
// sparse levels (undefined for dense), all contiguous, same floating dtype.
// Returns [N, total_dim]. With `records`, the levels flagged in `record`
// also write their corner records there (same rows and weights the backward
// would compute, so a backward from them is bit-identical).
torch::Tensor forward_cpu(const QueryLayout& layout, const torch::Tensor& points,
                          const std::vector<torch::Tensor>& features,
                          const std::vector<torch::Tensor>& index,
                          const std::vector<bool>& record = {}, CornerRecords* records = nullptr);

// Feature gradients from a forward's records: grad_features[l] ([N_l, d_l])
// for every level with need_feature[l] and records; the others stay undefined.
void scatter_features_cpu(const QueryLayout& layout, const std::vector<torch::Tensor>& features,
                          const CornerRecords& records, const torch::Tensor& grad_out,
                          const std::vector<bool>& need_feature,
                          std::vector<torch::Tensor>& grad_features);

// Backward of forward_cpu for grad_out [N, total_dim]. Fills grad_points
// ([N,3], when need_points) and grad_features[l] ([N_l, d_l], when need_feature[l]);
// the others stay undefined.
void backward_cpu(const QueryLayout& layout, const torch::Tensor& points,
                  const std::vector<torch::Tensor>& features,
                  const std::vector<torch::Tensor>& index, const torch::Tensor& grad_out,
                  bool need_points, const std::vector<bool>& need_feature,
                  torch::Tensor& grad_points, std::vector<torch::Tensor>& grad_features);

}  // namespace higs::grid_query_detail
