#include "core/synth/sdf.h"

#include <ATen/Parallel.h>

#include <limits>

#include "core/synth/flat.h"
#include "core/base/tensor_check.h"

namespace higs::synth {
namespace {

double background_sdf_raw(const SynthGeometry& g, const double x[3]) {
  if (g.free_space == FreeSpaceKind::kAboveGround) return x[2] - g.ground_z;
  // Exact for a union of boxes: the unsigned distance to its boundary
  // rectangles, positive inside the union.
  double d = std::numeric_limits<double>::infinity();
  for (const auto& r : g.background) d = std::min(d, rect_distance(r, x));
  return inside_free_boxes(g, Eigen::Vector3d(x[0], x[1], x[2])) ? d : -d;
}

// min over objects, skipping objects whose AABB is at least `best` away.
double objects_sdf_raw(const FlatScene& f, const double x[3], double best) {
  for (const auto& o : f.objects) {
    if (aabb_distance(o.lo, o.hi, x) >= best) continue;
    for (int k = o.first_part; k < o.first_part + o.num_parts; ++k) {
      best = std::min(best, flat_part_sdf(f.parts[k], x));
    }
  }
  return best;
}

torch::Tensor run(const SynthGeometry& g, const torch::Tensor& points, bool with_background) {
  check_tensor(points, "points", {-1, 3}, torch::kFloat32);
  const torch::Tensor pts = points.contiguous();
  const int64_t n = pts.size(0);
  torch::Tensor out = torch::empty({n}, torch::kFloat32);
  const float* p = pts.data_ptr<float>();
  float* o = out.data_ptr<float>();
  const FlatScene flat = flatten(g);
  at::parallel_for(0, n, 1024, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const double x[3] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
      const double bg = with_background ? background_sdf_raw(g, x)
                                        : std::numeric_limits<double>::infinity();
      o[i] = static_cast<float>(objects_sdf_raw(flat, x, bg));
    }
  });
  return out;
}

}  // namespace

double primitive_sdf(const Primitive& prim, const Eigen::Vector3d& p_world) {
  SynthObject o;
  o.parts = {prim};
  SynthGeometry g;
  g.objects = {o};
  const FlatScene f = flatten(g);
  const double x[3] = {p_world.x(), p_world.y(), p_world.z()};
  return flat_part_sdf(f.parts[0], x);
}

double background_sdf(const SynthGeometry& g, const Eigen::Vector3d& p_world) {
  const double x[3] = {p_world.x(), p_world.y(), p_world.z()};
  return background_sdf_raw(g, x);
}

torch::Tensor geometry_sdf(const SynthGeometry& g, const torch::Tensor& points) {
  return run(g, points, true);
}

torch::Tensor objects_sdf(const SynthGeometry& g, const torch::Tensor& points) {
  return run(g, points, false);
}

torch::Tensor scene_sdf(const IndoorScene& scene, const torch::Tensor& points) {
  return geometry_sdf(make_indoor_geometry(scene), points);
}

}  // namespace higs::synth
