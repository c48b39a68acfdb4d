// Where two submaps overlap (Sec. 3.4.2 of the paper): the pairs of submaps
// whose posed boxes intersect (the edge set E of Eq. latent_pgo), and the
// point sets the alignment costs are summed over:
//   I^{uv}_l (Eq. latent_pairwise_cost): level-l lattice vertices z of the
//            source submap u that u observed and that, moved into the target
//            submap v by (T^w_v)^-1 T^w_u, lie in space v observed;
//   J^{uv}   (Eq. sdf_pairwise_cost): observed points of u near its surface,
//            here the finest-level vertices of u with |h^u| below a band,
//            again inside v's observed space.
// "Observed" is the submap's observed grid (sdf_map_io.h): a point counts
// when all 8 vertices of its observed cell are marked; a submap without one
// observed its whole box. Requiring both submaps to have observed a point
// keeps the cost away from features neither mapping step ever touched
// (their random initialisation carries no information to align).
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <vector>

#include "core/grid/grid_spec.h"
#include "models/fields/sdf_map_io.h"

namespace higs {

struct SubmapPair {
  int source = 0;  // u: the submap whose vertices are moved
  int target = 0;  // v: the submap they are queried in
};

// Separating-axis test of the two oriented boxes (GridSpec bounds under
// their world poses). Touching boxes count as intersecting.
bool submap_boxes_intersect(const GridSpec& a, const Eigen::Matrix4d& T_world_a, const GridSpec& b,
                            const Eigen::Matrix4d& T_world_b);

// Every ordered pair (u, v), u != v, of submaps whose boxes intersect under
// T_world_submap (one pose per submap of `map`).
std::vector<SubmapPair> overlapping_pairs(const SdfMap& map,
                                          const std::vector<Eigen::Matrix4d>& T_world_submap);

// p_submap: [N,3] float, submap frame -> [N] bool: inside the submap's box
// shrunk by margin_m on every side, and observed by it.
torch::Tensor observed_by(const SdfSubmap& submap, const torch::Tensor& p_submap, double margin_m = 0.0);

// [K,3] float64, submap frame: the vertices of `level` (0 = coarse) of the
// submap's grid that lie in its observed space.
torch::Tensor observed_level_vertices(const SdfSubmap& submap, int level);

// [K,3] float64, submap frame: points on the submap's own zero level set,
// the finest-level observed vertices with |h| < half a voxel projected along
// the SDF gradient (x - h grad h / |grad h|^2). At most max_points (a seeded
// random subset; 0 = all). The clouds of the ICP baseline.
torch::Tensor submap_surface_points(const SdfSubmap& submap, int64_t max_points, uint64_t seed);

// A seeded random subset of at most max_rows rows (all when fewer; 0 = all).
torch::Tensor subsample_rows(const torch::Tensor& rows, int64_t max_rows, uint64_t seed);

}  // namespace higs
