#include "models/grounding/anchor_front.h"

#include <array>

#include "core/base/tensor_check.h"
#include "models/grounding/relational_grounding.h"

namespace higs {
namespace {

// The box's top: points above this share of its height (the backrest of a
// chair of seat 0.45 m and back 0.35-0.5 m, a sofa's back above its arms, a
// headboard above the pillows).
constexpr double kTopShare = 0.75;
// The top's centroid counts as off-centre beyond this share of the half
// extent along its direction (a table's top is centred: ~0).
constexpr double kMinBackOffset = 0.6;
// A wall: surface points within kWallSlabM behind a face, over the face's
// middle 80 % and from just above the box's top to kWallRiseM higher (a
// wall rises past the furniture in front of it; the furniture beside it,
// e.g. a bed beside a nightstand, mostly does not), at least
// kMinWallDensity per (5 cm)^2 of that window, and at least twice as many
// as behind the opposite face.
constexpr double kWallSlabM = 0.3;
constexpr double kWallRiseM = 0.5;
constexpr double kMinWallDensity = 0.3;
constexpr double kPointSpacingM = 0.05;

torch::Tensor in_range(const torch::Tensor& v, double lo, double hi) { return v.ge(lo) & v.le(hi); }

Eigen::Vector2d from_back(const torch::Tensor& points, const BoxExtent& b) {
  const double margin = 0.02;
  const torch::Tensor x = points.select(1, 0), y = points.select(1, 1), z = points.select(1, 2);
  const double top = b.min.z() + kTopShare * (b.max.z() - b.min.z());
  const torch::Tensor in = in_range(x, b.min.x() - margin, b.max.x() + margin) &
                           in_range(y, b.min.y() - margin, b.max.y() + margin) & in_range(z, top, b.max.z() + margin);
  if (in.sum().item<int64_t>() < 3) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d centre = 0.5 * (b.min + b.max).head<2>();
  const Eigen::Vector2d half = 0.5 * (b.max - b.min).head<2>().cwiseMax(1e-3);
  const Eigen::Vector2d offset(x.masked_select(in).mean().item<double>() - centre.x(),
                               y.masked_select(in).mean().item<double>() - centre.y());
  // The offset in units of the half extent: large along the back's axis.
  const Eigen::Vector2d relative = offset.cwiseQuotient(half);
  if (relative.norm() < kMinBackOffset) return Eigen::Vector2d::Zero();
  return -offset.normalized();  // the back is where the top leans; the front is opposite
}

Eigen::Vector2d from_wall(const torch::Tensor& points, const BoxExtent& b) {
  const torch::Tensor x = points.select(1, 0), y = points.select(1, 1), z = points.select(1, 2);
  const torch::Tensor z_in = in_range(z, b.max.z() + 0.05, b.max.z() + 0.05 + kWallRiseM);
  const double h = kWallRiseM;
  // Directions +x, -x, +y, -y and the density of points behind each face.
  const std::array<Eigen::Vector2d, 4> dirs = {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1),
                                               Eigen::Vector2d(0, -1)};
  std::array<double, 4> density{};
  for (int k = 0; k < 4; ++k) {
    const bool along_x = k < 2;
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    const torch::Tensor& normal = along_x ? x : y;
    const torch::Tensor& lateral = along_x ? y : x;
    const double face = along_x ? (sign > 0 ? b.max.x() : b.min.x()) : (sign > 0 ? b.max.y() : b.min.y());
    const double lo = along_x ? b.min.y() : b.min.x(), hi = along_x ? b.max.y() : b.max.x();
    const double inset = 0.1 * (hi - lo);
    const torch::Tensor behind = sign > 0 ? in_range(normal, face, face + kWallSlabM)
                                          : in_range(normal, face - kWallSlabM, face);
    const torch::Tensor in = behind & in_range(lateral, lo + inset, hi - inset) & z_in;
    const double cells = std::max((hi - lo - 2 * inset) * h / (kPointSpacingM * kPointSpacingM), 1.0);
    density[size_t(k)] = double(in.sum().item<int64_t>()) / cells;
  }
  int best = 0;
  for (int k = 1; k < 4; ++k) best = density[size_t(k)] > density[size_t(best)] ? k : best;
  const double opposite = density[size_t(best ^ 1)];
  if (density[size_t(best)] < kMinWallDensity || density[size_t(best)] < 2 * opposite) return Eigen::Vector2d::Zero();
  return -dirs[size_t(best)];  // the wall is behind; the front faces away from it
}

}  // namespace

Eigen::Vector2d anchor_front(const torch::Tensor& points, const BoxExtent& box) {
  check_tensor(points, "anchor_front: points", {-1, 3}, torch::kFloat32);
  if (points.size(0) == 0) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d back = from_back(points, box);
  return back.squaredNorm() > 0 ? back : from_wall(points, box);
}

}  // namespace higs
