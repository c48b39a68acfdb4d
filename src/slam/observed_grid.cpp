#include "slam/observed_grid.h"

#include "core/error.h"
#include "core/tensor_check.h"

namespace higs {

ObservedGridBuilder::ObservedGridBuilder(const GridSpec& map_spec, double voxel_size_m) {
  spec_.bounds_min = map_spec.bounds_min;
  spec_.bounds_max = map_spec.bounds_max;
  spec_.levels = {LevelSpec{voxel_size_m, 1, false}};
  spec_.validate("observed grid");
  marks_ = torch::zeros({spec_.num_vertices(0)}, torch::kUInt8);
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
  const int64_t YZ = res[1] * res[2], Z = res[2];
  const auto base = c.select(1, 0) * YZ + c.select(1, 1) * Z + c.select(1, 2);
  // Cells visited many times collapse before the 8-corner scatter.
  const auto cells = std::get<0>(at::_unique(base, /*sorted=*/false));
  for (int dx = 0; dx < 2; ++dx) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dz = 0; dz < 2; ++dz) marks_.index_fill_(0, cells + (dx * YZ + dy * Z + dz), 1);
    }
  }
}

double ObservedGridBuilder::fraction_observed() const {
  return marks_.to(torch::kFloat64).mean().item<double>();
}

HierarchicalGrid ObservedGridBuilder::build() const {
  GridInitConfig init;
  init.type = "zeros";
  HierarchicalGrid grid(spec_, init);
  grid->set_level(0, marks_.to(torch::kFloat32).unsqueeze(1));
  grid->set_level_frozen(0, true);
  return grid;
}

}  // namespace higs
