// Hierarchical implicit feature grid (Definition 1, Sec. 4.1 of the paper;
// docs/ARCHITECTURE.md) as a torch::nn::Module.
//
// Per level l (GridSpec, coarse to fine), with [X,Y,Z] = spec.resolution(l):
//   dense:  parameter "level<l>_features" F_l [X*Y*Z, d_l]; vertex (x,y,z) is
//           row x*Y*Z + y*Z + z (the implicit index q_l).
//   sparse: parameter "level<l>_features" F_l [N_l, d_l] and buffer
//           "level<l>_index" Q_l [X,Y,Z] int32, Q_l = -1 where no feature is
//           stored (a zero feature), else the row of F_l. Rows are added by
//           allocate_near() around observed surface points.
// query() runs the fused op of core/grid_query.h over all levels.
#pragma once
#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/grid_spec.h"

namespace higs {

// How feature rows start: dense levels at construction, sparse rows when
// allocate_near() adds them.
struct GridInitConfig {
  std::string type = "normal";       // "zeros" or "normal" (mean 0, std below)
  double std = 0.01;
  std::string grow_type = "normal";  // rows added to sparse levels
  double grow_std = 0.01;

  static GridInitConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// Name of level l's tensor `what` in the module and in TorchScript exports:
// "level<l>_<what>" (one definition, so exports never drift from the grid).
std::string grid_level_name(int l, const char* what);

struct LevelMemory {
  int64_t feature_rows = 0;   // N_l
  int64_t feature_bytes = 0;  // F_l
  int64_t index_bytes = 0;    // Q_l (0 for dense levels)
  int64_t total_bytes() const { return feature_bytes + index_bytes; }
};

class HierarchicalGridImpl : public torch::nn::Module {
 public:
  // dtype: floating dtype of the features (float32 for mapping, float64 for
  // gradient checks). The spec is validated.
  explicit HierarchicalGridImpl(GridSpec spec, GridInitConfig init = {},
                                torch::Dtype dtype = torch::kFloat32);

  const GridSpec& spec() const { return spec_; }
  int num_levels() const { return spec_.num_levels(); }

  // points: [N,3] float32/float64, grid frame -> [N, spec().total_feature_dim()]
  // (zero rows outside the bounds; disabled levels give zero columns).
  torch::Tensor query(const torch::Tensor& points) const;

  // Allocates, on every sparse level, all 8 vertices of each cell whose box
  // lies within distance_m of some point. points: [N,3] float, grid frame (CPU).
  // Existing rows keep their values; new rows follow GridInitConfig::grow_*.
  // Replaces the storage of F_l: an optimizer holding it must be rebuilt
  // (Adam's moment buffers have the old row count). Returns the rows added.
  int64_t allocate_near(const torch::Tensor& points, double distance_m);
  int64_t allocate_near(int level, const torch::Tensor& points, double distance_m);

  // A disabled level contributes zeros to query() and receives no gradient
  // (coarse-to-fine schedules, Sec. 4.2 / App. B.1).
  void set_level_enabled(int level, bool enabled);
  bool level_enabled(int level) const;
  // A frozen level keeps requires_grad off (its features are constants).
  void set_level_frozen(int level, bool frozen);
  bool level_frozen(int level) const;

  // Bytes held per level (features and lookup tensor).
  std::vector<LevelMemory> memory_bytes() const;
  int64_t total_memory_bytes() const;

  int64_t num_feature_rows(int level) const;
  // The parameter F_l itself (shares storage; [N_l, d_l]).
  torch::Tensor level_features(int level) const;
  // Q_l [X,Y,Z] int32 for a sparse level, an undefined tensor for a dense one.
  torch::Tensor level_index(int level) const;
  // Replaces F_l (and Q_l for a sparse level) after checking shapes, dtype and
  // index range; converts to the grid's dtype/device. Used by the map loader
  // and by encoders. features: [X*Y*Z, d_l] dense or [N_l, d_l] sparse;
  // index: [X,Y,Z] int32 with values in [-1, N_l) (sparse only).
  void set_level(int level, const torch::Tensor& features,
                 const torch::Tensor& index = torch::Tensor());

  const std::vector<torch::Tensor>& features() const { return features_; }
  const std::vector<torch::Tensor>& indices() const { return index_; }

  // Module::to would cast the int32 lookup tensors with the features; these
  // overloads cast the features only.
  using torch::nn::Module::to;
  void to(torch::Device device, torch::Dtype dtype, bool non_blocking = false) override;
  void to(torch::Dtype dtype, bool non_blocking = false) override;

 private:
  void check_level(int level) const;
  torch::Tensor init_rows(int64_t rows, int64_t dim, const std::string& type, double std) const;

  GridSpec spec_;
  GridInitConfig init_;
  std::vector<torch::Tensor> features_;  // same TensorImpl as the registered parameters
  std::vector<torch::Tensor> index_;     // registered buffers; undefined for dense levels
  std::vector<bool> enabled_;
};

TORCH_MODULE(HierarchicalGrid);

}  // namespace higs
