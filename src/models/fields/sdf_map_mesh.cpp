#include "models/fields/sdf_map_mesh.h"

#include "core/geometry/eigen_bridge.h"
#include "core/base/error.h"

namespace higs {

TriangleMesh extract_sdf_map_mesh(const SdfMap& map, const MarchingCubesConfig& config) {
  if (!map.field) throw Error("extract_sdf_map_mesh: the map has no SDF field");
  torch::NoGradGuard no_grad;
  SdfField field = map.field;  // the holder's non-const accessors; same module
  const GridSpec& spec = field->grid()->spec();
  const Eigen::Matrix4d& T = map.field->T_world_submap();
  // The lattice lives in the submap frame (axis-aligned with the grid), so
  // the field is sampled at world points R p + t.
  const torch::Tensor R = to_tensor(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), torch::kFloat32);
  const torch::Tensor t =
      torch::tensor({T(0, 3), T(1, 3), T(2, 3)}, torch::kFloat64).to(torch::kFloat32);
  const SdfFunction fn = [&](const torch::Tensor& p_submap) {
    const torch::Tensor p_world = torch::addmm(t, p_submap, R.t());
    SdfBatch b;
    b.sdf = field->sdf_no_grad(p_world, config.chunk_vertices);
    if (map.observed) b.valid = observed_mask(map, p_world);
    return b;
  };
  TriangleMesh mesh = extract_mesh(fn, spec.bounds_min, spec.bounds_max, config);
  if (mesh.num_vertices() > 0) {
    mesh.vertices = torch::addmm(t, mesh.vertices, R.t());
    if (mesh.normals.defined()) mesh.normals = torch::matmul(mesh.normals, R.t());
  }
  return mesh;
}

}  // namespace higs
