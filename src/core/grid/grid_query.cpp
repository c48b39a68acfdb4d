// Autograd wrapper, input contracts and the device switch of the fused grid
// query. Kernels live per device (grid_query_cpu.cpp); a CUDA build adds its
// kernels and one branch in kernels_for().
#include "core/grid/grid_query.h"

#include <algorithm>

#include "core/grid/kernels/grid_query_kernel.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace grid_query_detail {

QueryLayout QueryLayout::from_spec(const GridSpec& spec, const std::vector<bool>& enabled) {
  QueryLayout q;
  for (int a = 0; a < 3; ++a) {
    q.bounds_min[a] = spec.bounds_min[a];
    q.bounds_max[a] = spec.bounds_max[a];
  }
  for (int l = 0; l < spec.num_levels(); ++l) {
    LevelLayout L;
    L.voxel_size_m = spec.levels[l].voxel_size_m;
    const auto r = spec.resolution(l);
    for (int a = 0; a < 3; ++a) L.res[a] = r[a];
    L.feature_dim = spec.levels[l].feature_dim;
    L.out_offset = q.total_dim;
    L.sparse = spec.levels[l].sparse;
    L.enabled = enabled.empty() ? true : enabled[l];
    q.total_dim += L.feature_dim;
    q.levels.push_back(L);
  }
  return q;
}

std::vector<double> QueryLayout::pack() const {
  std::vector<double> p(bounds_min, bounds_min + 3);
  p.insert(p.end(), bounds_max, bounds_max + 3);
  for (const LevelLayout& L : levels) {
    p.insert(p.end(), {L.voxel_size_m, double(L.res[0]), double(L.res[1]), double(L.res[2]),
                       double(L.feature_dim), double(L.sparse), double(L.enabled)});
  }
  return p;
}

QueryLayout QueryLayout::unpack(const std::vector<double>& p) {
  constexpr size_t kHeader = 6, kPerLevel = 7;
  TORCH_CHECK(p.size() >= kHeader && (p.size() - kHeader) % kPerLevel == 0,
              "grid_query: corrupt saved layout");
  QueryLayout q;
  for (int a = 0; a < 3; ++a) {
    q.bounds_min[a] = p[a];
    q.bounds_max[a] = p[3 + a];
  }
  for (size_t i = kHeader; i < p.size(); i += kPerLevel) {
    LevelLayout L;
    L.voxel_size_m = p[i];
    for (int a = 0; a < 3; ++a) L.res[a] = static_cast<int64_t>(p[i + 1 + a]);
    L.feature_dim = static_cast<int64_t>(p[i + 4]);
    L.sparse = p[i + 5] != 0.0;
    L.enabled = p[i + 6] != 0.0;
    L.out_offset = q.total_dim;
    q.total_dim += L.feature_dim;
    q.levels.push_back(L);
  }
  return q;
}

}  // namespace grid_query_detail

namespace {

using grid_query_detail::QueryLayout;
using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

using grid_query_detail::CornerRecords;
using ForwardKernel = torch::Tensor (*)(const QueryLayout&, const torch::Tensor&,
                                        const std::vector<torch::Tensor>&,
                                        const std::vector<torch::Tensor>&,
                                        const std::vector<bool>&, CornerRecords*);
using BackwardKernel = void (*)(const QueryLayout&, const torch::Tensor&,
                                const std::vector<torch::Tensor>&,
                                const std::vector<torch::Tensor>&, const torch::Tensor&, bool,
                                const std::vector<bool>&, torch::Tensor&,
                                std::vector<torch::Tensor>&);

using ScatterKernel = void (*)(const QueryLayout&, const std::vector<torch::Tensor>&,
                               const CornerRecords&, const torch::Tensor&,
                               const std::vector<bool>&, std::vector<torch::Tensor>&);

struct Kernels {
  ForwardKernel forward;
  BackwardKernel backward;
  ScatterKernel scatter;
};

// The one place that picks kernels by device.
Kernels kernels_for(const torch::Device& device) {
  if (device.is_cpu()) {
    return {grid_query_detail::forward_cpu, grid_query_detail::backward_cpu,
            grid_query_detail::scatter_features_cpu};
  }
  TORCH_CHECK(false, "grid_query: this build has kernels for CPU tensors only, got ", device,
              "; move the grid and the points to the CPU");
}

class GridQueryFunction : public torch::autograd::Function<GridQueryFunction> {
 public:
  // features is a TensorList so that every F_l is an autograd input; index,
  // layout and the record flags are plain arguments (no gradient). Levels
  // flagged in `record` keep their corner records for a backward without
  // point gradient.
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& points,
                               at::TensorList features, const std::vector<torch::Tensor>& index,
                               const std::vector<double>& packed_layout,
                               const std::vector<bool>& record) {
    const QueryLayout layout = QueryLayout::unpack(packed_layout);
    std::vector<torch::Tensor> feats(features.begin(), features.end());
    const size_t L = feats.size();
    CornerRecords records;
    const bool any_record = std::find(record.begin(), record.end(), true) != record.end();
    torch::Tensor out = kernels_for(points.device())
                            .forward(layout, points, feats, index, record, any_record ? &records : nullptr);
    variable_list to_save{points};
    to_save.insert(to_save.end(), feats.begin(), feats.end());
    to_save.insert(to_save.end(), index.begin(), index.end());
    for (size_t l = 0; l < L; ++l) {
      to_save.push_back(any_record ? records.rows[l] : torch::Tensor());
      to_save.push_back(any_record ? records.weights[l] : torch::Tensor());
    }
    ctx->save_for_backward(to_save);
    ctx->saved_data["layout"] = packed_layout;
    return out;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grad_outputs) {
    const QueryLayout layout = QueryLayout::unpack(ctx->saved_data["layout"].toDoubleVector());
    const variable_list saved = ctx->get_saved_variables();
    const size_t L = layout.levels.size();
    const torch::Tensor& points = saved[0];
    std::vector<torch::Tensor> feats(saved.begin() + 1, saved.begin() + 1 + L);
    std::vector<torch::Tensor> index(saved.begin() + 1 + L, saved.begin() + 1 + 2 * L);
    CornerRecords records;
    for (size_t l = 0; l < L; ++l) {
      records.rows.push_back(saved[1 + 2 * L + 2 * l]);
      records.weights.push_back(saved[2 + 2 * L + 2 * l]);
    }
    const bool need_points = ctx->needs_input_grad(0);
    std::vector<bool> need_feature(L);
    bool recorded = true;
    for (size_t l = 0; l < L; ++l) {
      need_feature[l] = ctx->needs_input_grad(1 + l);
      if (need_feature[l] && layout.levels[l].enabled && !records.rows[l].defined()) recorded = false;
    }

    torch::Tensor grad_out = grad_outputs[0].to(points.scalar_type()).contiguous();
    torch::Tensor grad_points;
    std::vector<torch::Tensor> grad_features;
    const Kernels k = kernels_for(points.device());
    if (!need_points && recorded) {
      k.scatter(layout, feats, records, grad_out, need_feature, grad_features);
    } else {
      k.backward(layout, points, feats, index, grad_out, need_points, need_feature, grad_points,
                 grad_features);
    }

    // One entry per forward argument: points, each F_l, index, layout, record.
    variable_list grads{grad_points};
    grads.insert(grads.end(), grad_features.begin(), grad_features.end());
    grads.emplace_back();
    grads.emplace_back();
    grads.emplace_back();
    return grads;
  }
};

}  // namespace

torch::Tensor grid_query(const torch::Tensor& points, const GridSpec& spec,
                         const std::vector<torch::Tensor>& features,
                         const std::vector<torch::Tensor>& index,
                         const std::vector<bool>& enabled) {
  const size_t L = spec.levels.size();
  check_tensor(points, "grid_query: points", {-1, 3});
  TORCH_CHECK(points.is_floating_point(), "grid_query: points must be float32 or float64, got ",
              points.scalar_type());
  TORCH_CHECK(features.size() == L && index.size() == L, "grid_query: expected ", L,
              " feature and index tensors, got ", features.size(), " and ", index.size());
  TORCH_CHECK(enabled.empty() || enabled.size() == L, "grid_query: expected ", L,
              " enabled flags, got ", enabled.size());
  const auto dtype = features[0].scalar_type();
  TORCH_CHECK(dtype == torch::kFloat32 || dtype == torch::kFloat64,
              "grid_query: features must be float32 or float64, got ", dtype);

  std::vector<torch::Tensor> feats(L), idx(L);
  for (size_t l = 0; l < L; ++l) {
    const LevelSpec& ls = spec.levels[l];
    const int li = static_cast<int>(l);
    const std::string name = "grid_query: features[" + std::to_string(l) + "]";
    check_tensor(features[l], name.c_str(), {ls.sparse ? -1 : spec.num_vertices(li), ls.feature_dim},
                 dtype);
    TORCH_CHECK(features[l].device() == points.device(), name, " is on ", features[l].device(),
                ", points on ", points.device());
    feats[l] = features[l].contiguous();
    if (ls.sparse) {
      const auto r = spec.resolution(li);
      const std::string iname = "grid_query: index[" + std::to_string(l) + "]";
      check_tensor(index[l], iname.c_str(), {r[0], r[1], r[2]}, torch::kInt32);
      TORCH_CHECK(index[l].device() == points.device(), iname, " is on ", index[l].device(),
                  ", points on ", points.device());
      idx[l] = index[l].contiguous();
    }
  }
  const torch::Tensor pts = points.to(dtype).contiguous();
  // Records cost 64 bytes per point and level in float32; they are kept only
  // when a backward will want feature gradients and may skip the point
  // gradient (GradMode is off inside the autograd function, so decide here).
  std::vector<bool> record(L, false);
  const bool grad_mode = torch::GradMode::is_enabled();
  for (size_t l = 0; l < L; ++l) {
    record[l] = grad_mode && !points.requires_grad() && features[l].requires_grad() &&
                (enabled.empty() || enabled[l]);
  }
  return GridQueryFunction::apply(pts, at::TensorList(feats), idx,
                                  QueryLayout::from_spec(spec, enabled).pack(), record);
}

}  // namespace higs
