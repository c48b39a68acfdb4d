#include "slam/submaps/grid_growth.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"

namespace higs {
namespace {

double coarsest_voxel(const GridSpec& spec) {
  double v = 0;
  for (const auto& l : spec.levels) v = std::max(v, l.voxel_size_m);
  return v;
}

// Vertex offset of the old lattice inside the new one along every axis.
std::array<int64_t, 3> lattice_offset(const GridSpec& old_spec, const GridSpec& new_spec, int level) {
  const double v = old_spec.levels[level].voxel_size_m;
  std::array<int64_t, 3> off{};
  for (int a = 0; a < 3; ++a) {
    const double cells = (old_spec.bounds_min[a] - new_spec.bounds_min[a]) / v;
    off[a] = int64_t(std::llround(cells));
    if (std::abs(cells - double(off[a])) > 1e-6 || off[a] < 0) {
      throw Error("grow_grid: level " + std::to_string(level) + " of the new bounds does not contain the old lattice");
    }
  }
  return off;
}

// new[off : off + old] = old, as [X,Y,Z,...] blocks of the flat row layout.
void copy_block(const torch::Tensor& src, const std::array<int64_t, 3>& r_src, torch::Tensor dst,
                const std::array<int64_t, 3>& r_dst, const std::array<int64_t, 3>& off) {
  // Dense features are [X*Y*Z, d], sparse indices [X,Y,Z]: both as [X,Y,Z,-1].
  dst.view({r_dst[0], r_dst[1], r_dst[2], -1})
      .slice(0, off[0], off[0] + r_src[0])
      .slice(1, off[1], off[1] + r_src[1])
      .slice(2, off[2], off[2] + r_src[2])
      .copy_(src.reshape({r_src[0], r_src[1], r_src[2], -1}));
}

}  // namespace

bool spec_contains(const GridSpec& spec, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return (lo.array() >= spec.bounds_min.array()).all() && (hi.array() <= spec.bounds_max.array()).all();
}

GridSpec grown_spec(const GridSpec& spec, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  if (spec_contains(spec, lo, hi)) return spec;
  const double c = coarsest_voxel(spec);
  GridSpec out = spec;
  for (int a = 0; a < 3; ++a) {
    if (lo[a] < spec.bounds_min[a]) {
      // Whole coarse voxels below the old minimum keep every lattice aligned.
      out.bounds_min[a] = spec.bounds_min[a] - std::ceil((spec.bounds_min[a] - lo[a]) / c) * c;
    }
    if (hi[a] > spec.bounds_max[a]) {
      out.bounds_max[a] = spec.bounds_max[a] + std::ceil((hi[a] - spec.bounds_max[a]) / c) * c;
    }
  }
  return out;
}

HierarchicalGrid grow_grid(const HierarchicalGrid& grid, const GridSpec& spec, const GridInitConfig& init) {
  const GridSpec& old_spec = grid->spec();
  if (spec.levels != old_spec.levels) throw Error("grow_grid: the new spec has other levels than the grid");
  torch::NoGradGuard no_grad;
  const auto dtype = grid->level_features(0).scalar_type();
  HierarchicalGrid out(spec, init, dtype);
  out->to(grid->level_features(0).device());
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto off = lattice_offset(old_spec, spec, l);
    const auto r_old = old_spec.resolution(l), r_new = spec.resolution(l);
    if (spec.levels[l].sparse) {
      auto index = torch::full({r_new[0], r_new[1], r_new[2]}, -1, torch::kInt32);
      copy_block(grid->level_index(l), r_old, index, r_new, off);
      out->set_level(l, grid->level_features(l).detach().clone(), index);
    } else {
      auto features = out->level_features(l).detach().clone();
      copy_block(grid->level_features(l).detach(), r_old, features, r_new, off);
      out->set_level(l, features);
    }
    out->set_level_enabled(l, grid->level_enabled(l));
    out->set_level_frozen(l, grid->level_frozen(l));
  }
  return out;
}

}  // namespace higs
