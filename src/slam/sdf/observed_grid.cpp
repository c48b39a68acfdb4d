#include "slam/sdf/observed_grid.h"

#include "core/base/error.h"
#include "core/base/tensor_check.h"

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
  torch::NoGradGuard no_grad;
  const auto res = spec_.resolution(0);
  const double v = spec_.levels[0].voxel_size_m;
  auto p = points.detach().to(torch::kFloat64);
  const auto origin = torch::tensor({spec_.bounds_min.x(), spec_.bounds_min.y(), spec_.bounds_min.z()},
                                    torch::kFloat64);
  auto cell = ((p - origin) / v).floor();
  const auto last = torch::tensor({double(res[0] - 2), double(res[1] - 2), double(res[2] - 2)},
                                  torch::kFloat64);
  const auto inside = (cell >= 0).all(1).logical_and((cell <= last).all(1));
  auto c = cell.index_select(0, inside.nonzero().squeeze(1)).to(torch::kInt64);
  if (c.size(0) == 0) return;
  const int64_t cy = res[1] - 1, cz = res[2] - 1;
  cells_.index_fill_(0, c.select(1, 0) * (cy * cz) + c.select(1, 1) * cz + c.select(1, 2), 1);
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
