#include "core/grid/grid_query_reference.h"

#include "core/base/tensor_check.h"

namespace higs {

torch::Tensor grid_query_reference(const torch::Tensor& points, const GridSpec& spec,
                                   const std::vector<torch::Tensor>& features,
                                   const std::vector<torch::Tensor>& index,
                                   const std::vector<bool>& enabled) {
  check_tensor(points, "grid_query_reference: points", {-1, 3});
  const size_t L = spec.levels.size();
  TORCH_CHECK(features.size() == L && index.size() == L,
              "grid_query_reference: one feature and one index tensor per level");
  const auto opts = features[0].options();
  const torch::Tensor pts = points.to(features[0].scalar_type());
  const int64_t n = pts.size(0);
  const torch::Tensor lo = torch::tensor(
      {spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()}, opts.requires_grad(false));
  const torch::Tensor hi = torch::tensor(
      {spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()}, opts.requires_grad(false));
  // Same comparisons as the fused kernel: NaN counts as outside.
  const torch::Tensor inside = ((pts >= lo) & (pts <= hi)).all(1);

  std::vector<torch::Tensor> outs;
  for (size_t l = 0; l < L; ++l) {
    const LevelSpec& ls = spec.levels[l];
    if (!enabled.empty() && !enabled[l]) {
      outs.push_back(torch::zeros({n, ls.feature_dim}, opts.requires_grad(false)));
      continue;
    }
    const int li = static_cast<int>(l);
    const auto r = spec.resolution(li);
    const auto fopts = opts.requires_grad(false);
    // Divide by a [3] tensor, not a scalar: ATen turns division by a CPU
    // scalar into a multiplication by its reciprocal, which would put points on
    // cell faces into a different cell than the fused kernel's true division.
    const torch::Tensor voxel = torch::full({3}, ls.voxel_size_m, fopts);
    const torch::Tensor last_cell =
        torch::tensor({double(r[0] - 2), double(r[1] - 2), double(r[2] - 2)}, fopts);
    // Outside points are moved to bounds_min (finite cell indices); masked below.
    const torch::Tensor p_safe = torch::where(inside.unsqueeze(1), pts, lo);
    const torch::Tensor u = (p_safe - lo) / voxel;
    const torch::Tensor cell =
        torch::minimum(torch::maximum(torch::floor(u), torch::zeros_like(last_cell)), last_cell)
            .detach();
    const torch::Tensor t = u - cell;  // [N,3], carries the point gradient
    const torch::Tensor i0 = cell.to(torch::kInt64);
    const int64_t sx = r[1] * r[2], sy = r[2];
    const torch::Tensor base = i0.select(1, 0) * sx + i0.select(1, 1) * sy + i0.select(1, 2);
    const torch::Tensor& F = features[l];
    const torch::Tensor q_flat = ls.sparse ? index[l].reshape({-1}) : torch::Tensor();

    torch::Tensor out_l = torch::zeros({n, ls.feature_dim}, fopts);
    for (int k = 0; k < 8; ++k) {
      const int bx = (k >> 2) & 1, by = (k >> 1) & 1, bz = k & 1;
      const torch::Tensor lin = base + (bx * sx + by * sy + bz);
      auto axis_w = [&](int b, int a) { return b ? t.select(1, a) : 1 - t.select(1, a); };
      const torch::Tensor w = axis_w(bx, 0) * axis_w(by, 1) * axis_w(bz, 2);
      torch::Tensor rows = ls.sparse ? q_flat.index_select(0, lin).to(torch::kInt64) : lin;
      const torch::Tensor valid = inside & (rows >= 0);
      if (F.size(0) == 0) continue;  // nothing allocated: every corner is a zero feature
      const torch::Tensor gathered = F.index_select(0, rows.clamp_min(0));
      out_l = out_l + gathered * (w * valid.to(w.scalar_type())).unsqueeze(1);
    }
    outs.push_back(out_l);
  }
  return torch::cat(outs, 1);
}

}  // namespace higs
