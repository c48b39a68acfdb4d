// Default viewpoints for mesh pictures and the pose text of the render CLI.
#include <Eigen/Geometry>

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/mesh_ops.h"
#include "core/mesh_render.h"
#include "core/synth_trajectory.h"

namespace higs {

Eigen::Matrix4d default_mesh_view(const TriangleMesh& mesh, const PinholeCamera& cam,
                                  MeshView view) {
  check_mesh(mesh, "view mesh");
  cam.validate("view camera");
  if (mesh.num_vertices() == 0) throw Error("default mesh view: the mesh has no vertices");
  const torch::Tensor v = mesh.vertices.to(torch::kFloat64);
  const torch::Tensor lo_t = std::get<0>(v.min(0)), hi_t = std::get<0>(v.max(0));
  const Eigen::Vector3d lo(lo_t[0].item<double>(), lo_t[1].item<double>(), lo_t[2].item<double>());
  const Eigen::Vector3d hi(hi_t[0].item<double>(), hi_t[1].item<double>(), hi_t[2].item<double>());
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-3);
  const double tan_h = 0.5 * cam.width / cam.fx, tan_v = 0.5 * cam.height / cam.fy;
  constexpr double kMargin = 1.08;

  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (view == MeshView::kTop) {
    // Camera x = world +x, camera y (image down) = world -y, looking down -z.
    T.topLeftCorner<3, 3>() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    const double d = kMargin * std::max(0.5 * extent.x() / tan_h, 0.5 * extent.y() / tan_v);
    T.topRightCorner<3, 1>() = centre + Eigen::Vector3d(0, 0, 0.5 * extent.z() + d);
    return T;
  }
  // Oblique: 45 degrees above the horizon, azimuth 30 degrees from -y.
  const double radius = 0.5 * extent.norm();
  const double d = kMargin * radius / std::sin(std::atan(std::min(tan_h, tan_v)));
  const double az = -M_PI / 2 - M_PI / 6, el = M_PI / 4;
  const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  return synth::look_at_cam(centre + d * dir, centre);
}

Eigen::Matrix4d parse_pose_string(const std::string& text) {
  std::istringstream in(text);
  double v[7];
  for (double& x : v) {
    if (!(in >> x) || !std::isfinite(x)) {
      throw Error("pose '" + text + "': expected 7 numbers \"tx ty tz qx qy qz qw\"");
    }
  }
  std::string rest;
  if (in >> rest) throw Error("pose '" + text + "': more than 7 numbers");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(q.norm() > 1e-9)) throw Error("pose '" + text + "': the quaternion is zero");
  q.normalize();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = q.toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(v[0], v[1], v[2]);
  return T;
}

}  // namespace higs
