#include "slam/sdf/observed_grid.h"

#include <ATen/Parallel.h>

#include "core/base/error.h"
#include "core/base/tensor_check.h"

#include <cmath>

namespace higs {

ObservedGridBuilder::ObservedGridBuilder(const GridSpec& map_spec, double voxel_size_m) {
  spec_.bounds_min = map_spec.bounds_min;
  spec_.bounds_max = map_spec.bounds_max;
  spec_.levels = {LevelSpec{voxel_size_m, 1, false}};
  spec_.validate("observed grid");
  const auto r = spec_.resolution(0);
  cells_ = torch::zeros({(r[0] - 1) * (r[1] - 1) * (r[2] - 1)}, torch::kUInt8);
}

void ObservedGridBuilder::add(const torch::Tensor& points) {
  check_tensor(points, "points", {-1, 3});
  // One pass over the points, called every mapping step (the tensor-op
  // version cost ~1 ms per step of 27k samples). Same arithmetic per point
  // as visited(): cell = floor((p - min) / voxel) in double.
  const torch::Tensor p = points.detach().to(torch::kFloat64).contiguous();
  const auto res = spec_.resolution(0);
  const double v = spec_.levels[0].voxel_size_m;
  const double o[3] = {spec_.bounds_min.x(), spec_.bounds_min.y(), spec_.bounds_min.z()};
  const double last[3] = {double(res[0] - 2), double(res[1] - 2), double(res[2] - 2)};
  const int64_t cy = res[1] - 1, cz = res[2] - 1;
  const double* pp = p.data_ptr<double>();
  uint8_t* cells = cells_.data_ptr<uint8_t>();
  at::parallel_for(0, p.size(0), 4096, [&](int64_t begin, int64_t end) {
    for (int64_t n = begin; n < end; ++n) {
      double c[3];
      bool inside = true;  // NaN fails every comparison: outside
      for (int a = 0; a < 3; ++a) {
        c[a] = std::floor((pp[3 * n + a] - o[a]) / v);
        inside = inside && c[a] >= 0.0 && c[a] <= last[a];
      }
      if (!inside) continue;
      // Threads may mark one cell together; all write 1 (relaxed atomic store).
      __atomic_store_n(&cells[int64_t(c[0]) * (cy * cz) + int64_t(c[1]) * cz + int64_t(c[2])], uint8_t{1},
                       __ATOMIC_RELAXED);
    }
  });
}

void ObservedGridBuilder::regrid(const GridSpec& map_spec) {
  ObservedGridBuilder next(map_spec, spec_.levels[0].voxel_size_m);
  const double v = spec_.levels[0].voxel_size_m;
  const auto r_old = spec_.resolution(0), r_new = next.spec_.resolution(0);
  std::array<int64_t, 3> off{};
  for (int a = 0; a < 3; ++a) {
    const double cells = (spec_.bounds_min[a] - map_spec.bounds_min[a]) / v;
    off[a] = int64_t(std::llround(cells));
    if (std::abs(cells - double(off[a])) > 1e-6) {
      throw Error("observed grid: the new bounds are not a whole number of " + std::to_string(v) +
                  " m voxels away from the old ones");
    }
  }
  // Overlap of the old cell box (shifted by off) with the new one, per axis.
  std::array<int64_t, 3> lo_old{}, lo_new{}, len{};
  for (int a = 0; a < 3; ++a) {
    const int64_t start_new = std::max<int64_t>(0, off[a]);
    const int64_t end_new = std::min<int64_t>(r_new[a] - 1, off[a] + r_old[a] - 1);
    len[a] = std::max<int64_t>(0, end_new - start_new);
    lo_new[a] = start_new;
    lo_old[a] = start_new - off[a];
  }
  if (len[0] > 0 && len[1] > 0 && len[2] > 0) {
    const auto src = cells_.view({r_old[0] - 1, r_old[1] - 1, r_old[2] - 1})
                         .slice(0, lo_old[0], lo_old[0] + len[0])
                         .slice(1, lo_old[1], lo_old[1] + len[1])
                         .slice(2, lo_old[2], lo_old[2] + len[2]);
    next.cells_.view({r_new[0] - 1, r_new[1] - 1, r_new[2] - 1})
        .slice(0, lo_new[0], lo_new[0] + len[0])
        .slice(1, lo_new[1], lo_new[1] + len[1])
        .slice(2, lo_new[2], lo_new[2] + len[2])
        .copy_(src);
  }
  *this = std::move(next);
}

torch::Tensor ObservedGridBuilder::visited(const torch::Tensor& points) const {
  check_tensor(points, "points", {-1, 3});
  torch::NoGradGuard no_grad;
  const auto res = spec_.resolution(0);
  const double v = spec_.levels[0].voxel_size_m;
  const auto origin = torch::tensor({spec_.bounds_min.x(), spec_.bounds_min.y(), spec_.bounds_min.z()},
                                    torch::kFloat64);
  const auto cell = ((points.detach().to(torch::kFloat64) - origin) / v).floor();
  const auto last = torch::tensor({double(res[0] - 2), double(res[1] - 2), double(res[2] - 2)}, torch::kFloat64);
  const auto inside = (cell >= 0).all(1).logical_and((cell <= last).all(1));
  const auto c = torch::where(inside.unsqueeze(1), cell, torch::zeros_like(cell)).to(torch::kInt64);
  const int64_t cy = res[1] - 1, cz = res[2] - 1;
  const auto idx = c.select(1, 0) * (cy * cz) + c.select(1, 1) * cz + c.select(1, 2);
  return cells_.index_select(0, idx).to(torch::kBool).logical_and(inside);
}

namespace {
// Vertex marks [X,Y,Z] float32 from visited cells: a vertex is 1 when one of
// the (up to 8) cells that share it was visited, i.e. every visited cell has
// all 8 corners marked.
torch::Tensor vertex_marks(const torch::Tensor& cells, const std::array<int64_t, 3>& r) {
  const auto c = cells.to(torch::kFloat32).reshape({1, 1, r[0] - 1, r[1] - 1, r[2] - 1});
  return torch::max_pool3d(c, {2, 2, 2}, {1, 1, 1}, {1, 1, 1}).reshape({r[0], r[1], r[2]});
}
}  // namespace

double ObservedGridBuilder::fraction_observed() const {
  return vertex_marks(cells_, spec_.resolution(0)).to(torch::kFloat64).mean().item<double>();
}

HierarchicalGrid ObservedGridBuilder::build() const {
  GridInitConfig init;
  init.type = "zeros";
  HierarchicalGrid grid(spec_, init);
  grid->set_level(0, vertex_marks(cells_, spec_.resolution(0)).reshape({-1, 1}));
  grid->set_level_frozen(0, true);
  return grid;
}

}  // namespace higs
