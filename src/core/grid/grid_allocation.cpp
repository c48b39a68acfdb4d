#include "core/grid/grid_allocation.h"

#include <ATen/Parallel.h>

#include <atomic>
#include <cmath>
#include <memory>

#include "core/base/tensor_check.h"

namespace higs {
namespace {

constexpr int64_t kPointGrain = 1024;

// Squared distance from p to the interval [a, b] along one axis.
inline double axis_gap_sq(double p, double a, double b) {
  const double g = p < a ? a - p : (p > b ? p - b : 0.0);
  return g * g;
}

}  // namespace

torch::Tensor mark_vertices_near(const GridSpec& spec, int level, const torch::Tensor& points,
                                 double distance_m) {
  check_tensor(points, "mark_vertices_near: points", {-1, 3});
  TORCH_CHECK(distance_m >= 0.0 && std::isfinite(distance_m),
              "mark_vertices_near: distance_m must be finite and >= 0, got ", distance_m);
  const auto r = spec.resolution(level);
  const double v = spec.levels.at(level).voxel_size_m;
  const int64_t cx = r[0] - 1, cy = r[1] - 1, cz = r[2] - 1;  // cells per axis
  const torch::Tensor pts = points.to(torch::kCPU, torch::kFloat64).contiguous();
  const double* p = pts.data_ptr<double>();
  const int64_t n = pts.size(0);
  const double d2 = distance_m * distance_m;
  const Eigen::Vector3d lo = spec.bounds_min;

  // Cells first (parallel over points; many points mark the same cell, a
  // relaxed atomic store of 1 keeps that race-free), vertices from cells after.
  std::unique_ptr<std::atomic<uint8_t>[]> cells(new std::atomic<uint8_t>[cx * cy * cz]());
  at::parallel_for(0, n, kPointGrain, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const double* q = p + 3 * i;
      if (!(std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]))) continue;
      int64_t c_lo[3], c_hi[3];
      const int64_t c_max[3] = {cx - 1, cy - 1, cz - 1};
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        const double a_lo = std::floor((q[a] - distance_m - lo[a]) / v);
        const double a_hi = std::floor((q[a] + distance_m - lo[a]) / v);
        c_lo[a] = static_cast<int64_t>(std::max(a_lo, 0.0));
        c_hi[a] = static_cast<int64_t>(std::min(a_hi, double(c_max[a])));
        empty = empty || a_hi < 0.0 || a_lo > double(c_max[a]);
      }
      if (empty) continue;
      for (int64_t x = c_lo[0]; x <= c_hi[0]; ++x) {
        const double gx = axis_gap_sq(q[0], lo[0] + x * v, lo[0] + (x + 1) * v);
        if (gx > d2) continue;
        for (int64_t y = c_lo[1]; y <= c_hi[1]; ++y) {
          const double gxy = gx + axis_gap_sq(q[1], lo[1] + y * v, lo[1] + (y + 1) * v);
          if (gxy > d2) continue;
          for (int64_t z = c_lo[2]; z <= c_hi[2]; ++z) {
            if (gxy + axis_gap_sq(q[2], lo[2] + z * v, lo[2] + (z + 1) * v) > d2) continue;
            cells[(x * cy + y) * cz + z].store(1, std::memory_order_relaxed);
          }
        }
      }
    }
  });

  // A vertex is marked when one of its (up to 8) adjacent cells is.
  torch::Tensor marks = torch::zeros({r[0], r[1], r[2]}, torch::kBool);
  bool* m = marks.data_ptr<bool>();
  at::parallel_for(0, r[0], 1, [&](int64_t begin, int64_t end) {
    for (int64_t x = begin; x < end; ++x) {
      for (int64_t y = 0; y < r[1]; ++y) {
        for (int64_t z = 0; z < r[2]; ++z) {
          bool any = false;
          for (int64_t ix = std::max<int64_t>(x - 1, 0); ix <= std::min(x, cx - 1) && !any; ++ix)
            for (int64_t iy = std::max<int64_t>(y - 1, 0); iy <= std::min(y, cy - 1) && !any; ++iy)
              for (int64_t iz = std::max<int64_t>(z - 1, 0); iz <= std::min(z, cz - 1); ++iz)
                if (cells[(ix * cy + iy) * cz + iz].load(std::memory_order_relaxed)) {
                  any = true;
                  break;
                }
          m[(x * r[1] + y) * r[2] + z] = any;
        }
      }
    }
  });
  return marks;
}

torch::Tensor stored_vertex_ids(const torch::Tensor& index) {
  check_tensor(index, "stored_vertex_ids: index", {-1, -1, -1}, torch::kInt32);
  const torch::Tensor q = index.to(torch::kCPU).flatten();
  const torch::Tensor ids = (q >= 0).nonzero().squeeze(1);
  const torch::Tensor rows = q.index_select(0, ids).to(torch::kInt64);
  const int64_t n = ids.size(0);
  TORCH_CHECK(n == 0 || rows.max().item<int64_t>() == n - 1,
              "stored_vertex_ids: the index's rows are not 0..", n - 1);
  return torch::empty({n}, torch::kInt64).index_put_({rows}, ids);
}

}  // namespace higs
