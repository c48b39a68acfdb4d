// CPU kernels of the fused hierarchical grid query (Eq. 1-2 of the paper,
// trilinear kernel k_l). One pass over the points visits every level; no
// per-point tensor ops, raw pointers inside at::parallel_for.
//
// Feature gradient without races, deterministically: the backward first
// records, per point and level, the 8 corner rows and trilinear weights
// (parallel over points, 8 x (4 + sizeof(T)) bytes per point and level). Then
// the rows of F_l are split into one contiguous block per thread; each thread
// scans all records and accumulates only into the rows it owns. Every row is
// summed by one thread in point order, so the result is bit-identical for any
// thread count, with no atomics and no per-thread copies of F_l (which would
// cost threads x |F_l| memory and a reduction pass; a 0.1 m sparse level with
// 64 features is tens of MB per copy). The price is that each thread reads
// all 8N row records (4 bytes each), which is small next to the d-wide
// accumulations. When the points need no gradient (mapping), the forward
// writes the records itself and the backward is the scatter alone.
#include <ATen/Parallel.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <type_traits>

#include "core/grid/kernels/grid_query_kernel.h"

namespace higs::grid_query_detail {
namespace {

constexpr int64_t kPointGrain = 256;
// Points whose feature rows are prefetched together in the forward.
constexpr int64_t kPrefetchGroup = 8;

template <typename T>
struct LevelView {
  T origin[3];
  T voxel;
  int64_t res[3];
  int64_t stride_x, stride_y;  // linear vertex index x * Y*Z + y * Z + z
  int64_t dim, offset;
  const T* features;
  const int32_t* index;  // sparse lookup Q_l, nullptr for dense
  bool enabled;
};

// Corner c of a cell: bit 2 = +x, bit 1 = +y, bit 0 = +z.
template <typename T>
struct Cell {
  int64_t row[8];  // row of F_l, -1 = no feature (sparse -1 in Q_l)
  T w[2][3];       // per-axis weights: w[0][a] = 1 - t_a, w[1][a] = t_a
};

template <typename T>
std::vector<LevelView<T>> make_views(const QueryLayout& layout,
                                     const std::vector<torch::Tensor>& features,
                                     const std::vector<torch::Tensor>& index) {
  std::vector<LevelView<T>> views(layout.levels.size());
  for (size_t l = 0; l < views.size(); ++l) {
    const LevelLayout& L = layout.levels[l];
    LevelView<T>& v = views[l];
    for (int a = 0; a < 3; ++a) {
      v.origin[a] = static_cast<T>(layout.bounds_min[a]);
      v.res[a] = L.res[a];
    }
    v.voxel = static_cast<T>(L.voxel_size_m);
    v.stride_y = L.res[2];
    v.stride_x = L.res[1] * L.res[2];
    v.dim = L.feature_dim;
    v.offset = L.out_offset;
    v.features = features[l].data_ptr<T>();
    v.index = L.sparse && index[l].defined() ? index[l].data_ptr<int32_t>() : nullptr;
    v.enabled = L.enabled;
  }
  return views;
}

template <typename T>
inline bool inside_bounds(const T* p, const T* lo, const T* hi) {
  // Written so that NaN coordinates count as outside.
  return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] &&
         p[2] <= hi[2];
}

// Cell of point p at one level. The lower vertex is clamped to res - 2 so a
// point on the last vertex plane uses the last cell with t = 1 (the reference
// does the same, which keeps the one-sided point gradient identical).
template <typename T>
inline void locate(const T* p, const LevelView<T>& v, Cell<T>& c) {
  int64_t i0[3];
  for (int a = 0; a < 3; ++a) {
    const T u = (p[a] - v.origin[a]) / v.voxel;
    int64_t i = static_cast<int64_t>(std::floor(u));
    i = std::min<int64_t>(std::max<int64_t>(i, 0), v.res[a] - 2);
    const T t = u - static_cast<T>(i);
    i0[a] = i;
    c.w[0][a] = T(1) - t;
    c.w[1][a] = t;
  }
  const int64_t base = i0[0] * v.stride_x + i0[1] * v.stride_y + i0[2];
  for (int k = 0; k < 8; ++k) {
    const int64_t lin = base + ((k >> 2) & 1) * v.stride_x + ((k >> 1) & 1) * v.stride_y + (k & 1);
    c.row[k] = v.index ? static_cast<int64_t>(v.index[lin]) : lin;
  }
}

template <typename T>
inline T corner_weight(const Cell<T>& c, int k) {
  return c.w[(k >> 2) & 1][0] * c.w[(k >> 1) & 1][1] * c.w[k & 1][2];
}

// Row loops with the width D known at compile time (the widths grids use),
// or D = 0 for any width `dim`. A known width lets the compiler keep a row
// in registers and vectorise; the summation order is the same either way,
// so results do not depend on which variant runs.
template <int D, typename T>
inline void blend_cell(const Cell<T>& c, const T* features, int64_t dim, T* out) {
  if constexpr (D > 0) {
    T acc[D] = {};
    for (int k = 0; k < 8; ++k) {
      if (c.row[k] < 0) continue;
      const T w = corner_weight(c, k);
      const T* f = features + c.row[k] * D;
      for (int j = 0; j < D; ++j) acc[j] += w * f[j];
    }
    for (int j = 0; j < D; ++j) out[j] = acc[j];
  } else {
    std::fill(out, out + dim, T(0));
    for (int k = 0; k < 8; ++k) {
      if (c.row[k] < 0) continue;
      const T w = corner_weight(c, k);
      const T* f = features + c.row[k] * dim;
      for (int64_t j = 0; j < dim; ++j) out[j] += w * f[j];
    }
  }
}

template <int D, typename T>
inline T dot_row(const T* a, const T* b, int64_t dim) {
  const int64_t n = D > 0 ? D : dim;
  T dot = 0;
  for (int64_t j = 0; j < n; ++j) dot += a[j] * b[j];
  return dot;
}

template <int D, typename T>
inline void add_scaled_row(T w, const T* x, T* y, int64_t dim) {
  const int64_t n = D > 0 ? D : dim;
  for (int64_t j = 0; j < n; ++j) y[j] += w * x[j];
}

// Calls fn(std::integral_constant<int, D>) with D = dim for the usual widths, else 0.
template <typename Fn>
inline void with_width(int64_t dim, Fn&& fn) {
  switch (dim) {
    case 1: return fn(std::integral_constant<int, 1>{});
    case 4: return fn(std::integral_constant<int, 4>{});
    case 8: return fn(std::integral_constant<int, 8>{});
    case 16: return fn(std::integral_constant<int, 16>{});
    case 32: return fn(std::integral_constant<int, 32>{});
    case 64: return fn(std::integral_constant<int, 64>{});
    default: return fn(std::integral_constant<int, 0>{});
  }
}

// Cells of points [g0, g1) (at most kPrefetchGroup) on every enabled level,
// point-major in `cells`, and whether each point is inside the bounds. With
// Prefetch, their feature rows are prefetched: the loads of several points
// (cache misses on a fine level of megabytes) then overlap instead of
// waiting one after another.
template <bool Prefetch, typename T>
inline __attribute__((always_inline)) void locate_group(const T* pts, int64_t g0, int64_t g1, const T* lo,
                                                        const T* hi, const std::vector<LevelView<T>>& views,
                                                        Cell<T>* cells, bool* inside) {
  const size_t L = views.size();
  for (int64_t n = g0; n < g1; ++n) {
    const T* p = pts + 3 * n;
    inside[n - g0] = inside_bounds(p, lo, hi);
    if (!inside[n - g0]) continue;
    for (size_t l = 0; l < L; ++l) {
      const LevelView<T>& v = views[l];
      if (!v.enabled) continue;
      Cell<T>& cell = cells[size_t(n - g0) * L + l];
      locate(p, v, cell);
      for (int k = 0; Prefetch && k < 8; ++k) {
        if (cell.row[k] >= 0) __builtin_prefetch(v.features + cell.row[k] * v.dim);
      }
    }
  }
}

// rec_rows[l] / rec_w[l]: corner records of level l (nullptr = not recorded).
template <typename T>
void forward_typed(const QueryLayout& layout, const T* pts, int64_t n_points,
                   const std::vector<LevelView<T>>& views, T* out,
                   const std::vector<int32_t*>& rec_rows, const std::vector<T*>& rec_w) {
  const int64_t D = layout.total_dim;
  T lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<T>(layout.bounds_min[a]);
    hi[a] = static_cast<T>(layout.bounds_max[a]);
  }
  const size_t L = views.size();
  at::parallel_for(0, n_points, kPointGrain, [&](int64_t begin, int64_t end) {
    // Points go in groups (locate_group): all cells of a group are located
    // and their rows prefetched before any is blended. Same arithmetic per point.
    std::vector<Cell<T>> cells(kPrefetchGroup * L);
    bool inside[kPrefetchGroup];
    for (int64_t g0 = begin; g0 < end; g0 += kPrefetchGroup) {
      const int64_t g1 = std::min(end, g0 + kPrefetchGroup);
      locate_group<true>(pts, g0, g1, lo, hi, views, cells.data(), inside);
      for (int64_t n = g0; n < g1; ++n) {
        T* o = out + n * D;
        for (size_t l = 0; l < L; ++l) {
          const LevelView<T>& v = views[l];
          T* ol = o + v.offset;
          int32_t* rows = rec_rows[l] ? rec_rows[l] + 8 * n : nullptr;
          if (!inside[n - g0] || !v.enabled) {
            std::fill(ol, ol + v.dim, T(0));
            if (rows) std::fill(rows, rows + 8, int32_t{-1});
            continue;
          }
          const Cell<T>& cell = cells[size_t(n - g0) * L + l];
          with_width(v.dim, [&](auto width) { blend_cell<decltype(width)::value>(cell, v.features, v.dim, ol); });
          if (rows) {
            T* ws = rec_w[l] + 8 * n;
            for (int k = 0; k < 8; ++k) {
              rows[k] = static_cast<int32_t>(cell.row[k]);
              ws[k] = corner_weight(cell, k);
            }
          }
        }
      }
    }
  });
}

// Phase A of the backward (parallel over points): corner records for the
// feature gradient and the point gradient
//   d f_l / d x_a = (1 / voxel_l) * sum_k (d w_k / d t_a) F_l[row_k],
// contracted with grad_out as one dot product per corner.
template <typename T>
void backward_points_and_records(const QueryLayout& layout, const T* pts, int64_t n_points,
                                 const std::vector<LevelView<T>>& views, const T* grad_out,
                                 T* grad_points, const std::vector<int32_t*>& rec_rows,
                                 const std::vector<T*>& rec_w) {
  const int64_t D = layout.total_dim;
  T lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = static_cast<T>(layout.bounds_min[a]);
    hi[a] = static_cast<T>(layout.bounds_max[a]);
  }
  const size_t L = views.size();
  at::parallel_for(0, n_points, kPointGrain, [&](int64_t begin, int64_t end) {
    // Grouped like the forward: locate a group's cells and prefetch the
    // feature rows the point gradient reads, then compute.
    std::vector<Cell<T>> cells(kPrefetchGroup * L);
    bool inside[kPrefetchGroup];
    for (int64_t g0 = begin; g0 < end; g0 += kPrefetchGroup) {
      const int64_t g1 = std::min(end, g0 + kPrefetchGroup);
      if (grad_points) {
        locate_group<true>(pts, g0, g1, lo, hi, views, cells.data(), inside);
      } else {
        locate_group<false>(pts, g0, g1, lo, hi, views, cells.data(), inside);
      }
      for (int64_t n = g0; n < g1; ++n) {
        T gp[3] = {0, 0, 0};
        for (size_t l = 0; l < L; ++l) {
          const LevelView<T>& v = views[l];
          int32_t* rows = rec_rows[l] ? rec_rows[l] + 8 * n : nullptr;
          if (!inside[n - g0] || !v.enabled) {
            if (rows) std::fill(rows, rows + 8, int32_t{-1});
            continue;
          }
          const Cell<T>& cell = cells[size_t(n - g0) * L + l];
          if (rows) {
            T* ws = rec_w[l] + 8 * n;
            for (int k = 0; k < 8; ++k) {
              rows[k] = static_cast<int32_t>(cell.row[k]);
              ws[k] = corner_weight(cell, k);
            }
          }
          if (!grad_points) continue;
          const T* g = grad_out + n * D + v.offset;
          T gl[3] = {0, 0, 0};
          for (int k = 0; k < 8; ++k) {
            if (cell.row[k] < 0) continue;
            const T* f = v.features + cell.row[k] * v.dim;
            T dot = 0;
            with_width(v.dim, [&](auto width) { dot = dot_row<decltype(width)::value>(g, f, v.dim); });
            const int bx = (k >> 2) & 1, by = (k >> 1) & 1, bz = k & 1;
            // d w_k / d t_x = (+1 or -1) * w_y * w_z, and likewise for y, z.
            gl[0] += (bx ? dot : -dot) * cell.w[by][1] * cell.w[bz][2];
            gl[1] += (by ? dot : -dot) * cell.w[bx][0] * cell.w[bz][2];
            gl[2] += (bz ? dot : -dot) * cell.w[bx][0] * cell.w[by][1];
          }
          for (int a = 0; a < 3; ++a) gp[a] += gl[a] / v.voxel;
        }
        if (grad_points) {
          for (int a = 0; a < 3; ++a) grad_points[3 * n + a] = gp[a];
        }
      }
    }
  });
}

// Phase B: grad F_l[row] += w * grad_out[n, level columns], rows split into
// one block per thread (see the file comment).
template <int W, typename T>
void scatter_rows(const LevelView<T>& v, int64_t rows_total, int64_t n_points, int64_t D,
                  const int32_t* rec_rows, const T* rec_w, const T* grad_out, T* grad_f) {
  const int64_t blocks = std::min<int64_t>(at::get_num_threads(), rows_total);
  const int64_t n_rec = 8 * n_points;
  at::parallel_for(0, blocks, 1, [&](int64_t b_begin, int64_t b_end) {
    for (int64_t b = b_begin; b < b_end; ++b) {
      const int64_t lo = rows_total * b / blocks;
      const uint64_t span = static_cast<uint64_t>(rows_total * (b + 1) / blocks - lo);
      for (int64_t e = 0; e < n_rec; ++e) {
        // One unsigned compare rejects -1 records and rows of other blocks.
        const uint64_t rel = static_cast<uint64_t>(static_cast<int64_t>(rec_rows[e]) - lo);
        if (rel >= span) continue;
        const T* g = grad_out + (e >> 3) * D + v.offset;
        add_scaled_row<W>(rec_w[e], g, grad_f + static_cast<int64_t>(rec_rows[e]) * v.dim, v.dim);
      }
    }
  });
}

template <typename T>
void scatter_feature_grad(const LevelView<T>& v, int64_t rows_total, int64_t n_points,
                          int64_t D, const int32_t* rec_rows, const T* rec_w,
                          const T* grad_out, T* grad_f) {
  if (rows_total == 0) return;
  with_width(v.dim, [&](auto width) {
    scatter_rows<decltype(width)::value>(v, rows_total, n_points, D, rec_rows, rec_w, grad_out, grad_f);
  });
}

}  // namespace

torch::Tensor forward_cpu(const QueryLayout& layout, const torch::Tensor& points,
                          const std::vector<torch::Tensor>& features,
                          const std::vector<torch::Tensor>& index, const std::vector<bool>& record,
                          CornerRecords* records) {
  const int64_t n = points.size(0);
  const size_t L = layout.levels.size();
  torch::Tensor out = torch::empty({n, layout.total_dim}, points.options());
  if (records) {
    records->rows.assign(L, torch::Tensor());
    records->weights.assign(L, torch::Tensor());
  }
  AT_DISPATCH_FLOATING_TYPES(points.scalar_type(), "grid_query_forward_cpu", [&] {
    const auto views = make_views<scalar_t>(layout, features, index);
    std::vector<int32_t*> row_ptr(L, nullptr);
    std::vector<scalar_t*> w_ptr(L, nullptr);
    for (size_t l = 0; records && l < L && l < record.size(); ++l) {
      if (!record[l]) continue;
      // Written in full by the forward, so they start uninitialised.
      records->rows[l] = torch::empty({n, 8}, points.options().dtype(torch::kInt32));
      records->weights[l] = torch::empty({n, 8}, points.options());
      row_ptr[l] = records->rows[l].data_ptr<int32_t>();
      w_ptr[l] = records->weights[l].data_ptr<scalar_t>();
    }
    forward_typed<scalar_t>(layout, points.data_ptr<scalar_t>(), n, views,
                            out.data_ptr<scalar_t>(), row_ptr, w_ptr);
  });
  return out;
}

void scatter_features_cpu(const QueryLayout& layout, const std::vector<torch::Tensor>& features,
                          const CornerRecords& records, const torch::Tensor& grad_out,
                          const std::vector<bool>& need_feature,
                          std::vector<torch::Tensor>& grad_features) {
  const size_t L = layout.levels.size();
  grad_features.assign(L, torch::Tensor());
  AT_DISPATCH_FLOATING_TYPES(grad_out.scalar_type(), "grid_query_scatter_cpu", [&] {
    const std::vector<torch::Tensor> no_index(L);
    const auto views = make_views<scalar_t>(layout, features, no_index);
    for (size_t l = 0; l < L; ++l) {
      if (!need_feature[l] || l >= records.rows.size() || !records.rows[l].defined()) continue;
      grad_features[l] = torch::zeros_like(features[l]);
      const int64_t n = records.rows[l].size(0);
      scatter_feature_grad<scalar_t>(views[l], features[l].size(0), n, layout.total_dim,
                                     records.rows[l].data_ptr<int32_t>(),
                                     records.weights[l].data_ptr<scalar_t>(),
                                     grad_out.data_ptr<scalar_t>(),
                                     grad_features[l].data_ptr<scalar_t>());
    }
  });
}

void backward_cpu(const QueryLayout& layout, const torch::Tensor& points,
                  const std::vector<torch::Tensor>& features,
                  const std::vector<torch::Tensor>& index, const torch::Tensor& grad_out,
                  bool need_points, const std::vector<bool>& need_feature,
                  torch::Tensor& grad_points, std::vector<torch::Tensor>& grad_features) {
  const int64_t n = points.size(0);
  const size_t L = layout.levels.size();
  grad_features.assign(L, torch::Tensor());
  if (need_points) grad_points = torch::empty({n, 3}, points.options());
  AT_DISPATCH_FLOATING_TYPES(points.scalar_type(), "grid_query_backward_cpu", [&] {
    const auto views = make_views<scalar_t>(layout, features, index);
    // Records are written in full by phase A, so they start uninitialised.
    std::vector<std::unique_ptr<int32_t[]>> rows(L);
    std::vector<std::unique_ptr<scalar_t[]>> weights(L);
    std::vector<int32_t*> row_ptr(L, nullptr);
    std::vector<scalar_t*> w_ptr(L, nullptr);
    for (size_t l = 0; l < L; ++l) {
      // A disabled level contributed nothing: its gradient stays undefined (= zero).
      if (!need_feature[l] || !layout.levels[l].enabled) continue;
      grad_features[l] = torch::zeros_like(features[l]);
      rows[l].reset(new int32_t[8 * n]);
      weights[l].reset(new scalar_t[8 * n]);
      row_ptr[l] = rows[l].get();
      w_ptr[l] = weights[l].get();
    }
    const scalar_t* g = grad_out.data_ptr<scalar_t>();
    backward_points_and_records<scalar_t>(layout, points.data_ptr<scalar_t>(), n, views, g,
                                          need_points ? grad_points.data_ptr<scalar_t>() : nullptr,
                                          row_ptr, w_ptr);
    for (size_t l = 0; l < L; ++l) {
      if (!row_ptr[l]) continue;
      scatter_feature_grad<scalar_t>(views[l], features[l].size(0), n, layout.total_dim,
                                     row_ptr[l], w_ptr[l], g,
                                     grad_features[l].data_ptr<scalar_t>());
    }
  });
}

}  // namespace higs::grid_query_detail
