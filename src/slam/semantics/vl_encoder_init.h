// Learned initialisation of the VL grid (Sec. 3.2 / App. B.2 of the paper;
// Algorithm 1, lines 2-4, for the vision-language field): level by level,
// coarse first, the level's encoder predicts its features from the
// residuals r_j = normalise(h_vl(x_j)) - normalise(y_j) that the levels before it
// leave at the lifted points (h_vl with the finer levels at zero; the paper's
// "visual-language residuals"). Differentiable in the encoders, so training
// (train/encoder/vl_encoder_training.h) and mapping share this code.
#pragma once
#include <torch/types.h>

#include <vector>

#include "core/grid/hierarchical_grid.h"
#include "models/decoders/vl_decoder.h"
#include "models/encoders/vl_encoder.h"

namespace higs {

struct VlEncoding {
  std::vector<torch::Tensor> features;  // F_l per level, [N_l, d_l]
  std::vector<torch::Tensor> costs;     // cosine cost at the points with levels 0..l predicted (with_costs)
};

// grid: the (sparse) VL grid whose lookup tensors and spec define the rows;
// points [P,3] float32 grid frame, targets [P,D] float32; one encoder per
// level. Throws higs::Error when the counts or widths do not match.
// with_costs = false (mapping) skips the per-level costs: one decoder pass
// per level after the first instead of two per level. With target_rows
// ([P] int64) defined, targets is a table and point j's target is
// targets[target_rows[j]] (FeatureBank::feature_table / target_rows: per-mask
// features are then never expanded to every point).
VlEncoding encode_vl_levels(const HierarchicalGrid& grid, VlDecoder& decoder, std::vector<VlEncoder>& encoders,
                            const torch::Tensor& points, const torch::Tensor& targets, bool with_costs = true,
                            const torch::Tensor& target_rows = {});

// "vl_encoder_l<level + 1>.pt" and the encoders DIR/vl_encoder_l1.pt .. l<levels>.pt.
std::string vl_encoder_file_name(size_t level);
std::vector<VlEncoder> load_vl_encoders(const std::string& dir, size_t levels);

}  // namespace higs
