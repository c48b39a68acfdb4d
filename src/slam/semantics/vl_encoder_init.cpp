#include "slam/semantics/vl_encoder_init.h"

#include <filesystem>

#include "core/base/error.h"
#include "core/base/tensor_check.h"
#include "core/grid/grid_query.h"
#include "slam/semantics/vl_loss.h"

namespace higs {

VlEncoding encode_vl_levels(const HierarchicalGrid& grid, VlDecoder& decoder, std::vector<VlEncoder>& encoders,
                            const torch::Tensor& points, const torch::Tensor& targets, bool with_costs,
                            const torch::Tensor& target_rows) {
  const GridSpec& spec = grid->spec();
  if (int(encoders.size()) != spec.num_levels()) {
    throw Error("encode_vl_levels: " + std::to_string(encoders.size()) + " VL encoders for a " +
                std::to_string(spec.num_levels()) + "-level VL grid");
  }
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  check_tensor(targets, "targets", {target_rows.defined() ? -1 : points.size(0), decoder->config().output_dim},
               torch::kFloat32);
  if (target_rows.defined()) check_tensor(target_rows, "target_rows", {points.size(0)}, torch::kInt64);
  for (const auto& ls : spec.levels) {
    if (!ls.sparse) throw Error("encode_vl_levels: VL levels must be sparse");
  }
  VlEncoding out;
  std::vector<torch::Tensor> feats, index;
  for (int l = 0; l < spec.num_levels(); ++l) {
    feats.push_back(torch::zeros({grid->num_feature_rows(l), spec.levels[size_t(l)].feature_dim}));
    index.push_back(grid->level_index(l));
  }
  for (int l = 0; l < spec.num_levels(); ++l) {
    if (encoders[size_t(l)]->config().output_dim != spec.levels[size_t(l)].feature_dim) {
      throw Error("encode_vl_levels: the level-" + std::to_string(l + 1) + " VL encoder predicts " +
                  std::to_string(encoders[size_t(l)]->config().output_dim) + " features, the grid has " +
                  std::to_string(spec.levels[size_t(l)].feature_dim));
    }
    // Residual of the levels before l (Eq. 14-16 for VL: decoded minus target).
    // Level 0 sees zero features everywhere: one decoder row serves all points.
    // Directions only (unit_residual): external CLIP tables need not be unit.
    const auto h = l == 0 ? decoder->forward(torch::zeros({1, spec.total_feature_dim()}))
                          : decoder->forward(grid_query(points, spec, feats, index));
    feats[size_t(l)] = encoders[size_t(l)]->forward_residual(points, h, targets, target_rows, index[size_t(l)],
                                                             grid->num_feature_rows(l), spec.bounds_min,
                                                             spec.levels[size_t(l)].voxel_size_m);
    if (with_costs) {
      const auto y = target_rows.defined() ? targets.index_select(0, target_rows) : targets;
      out.costs.push_back(cosine_feature_loss(decoder->forward(grid_query(points, spec, feats, index)), y));
    }
  }
  out.features = feats;
  return out;
}

std::string vl_encoder_file_name(size_t level) { return "vl_encoder_l" + std::to_string(level + 1) + ".pt"; }

std::vector<VlEncoder> load_vl_encoders(const std::string& dir, size_t levels) {
  std::vector<VlEncoder> out;
  for (size_t l = 0; l < levels; ++l) {
    const std::string p = (std::filesystem::path(dir) / vl_encoder_file_name(l)).string();
    if (!std::filesystem::exists(p)) {
      throw Error("VL encoder '" + p + "' does not exist (train it with higs_train encoder --feature vl, or map with --init no-e)");
    }
    out.push_back(load_vl_encoder(p));
    out.back()->eval();
  }
  return out;
}

}  // namespace higs
