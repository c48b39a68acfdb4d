// Default viewpoints for mesh pictures and the pose text of the render CLI.
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/base/error.h"
#include "core/mesh/mesh_ops.h"
#include "core/viz/mesh_render.h"
#include "core/synth/trajectory.h"

namespace higs {

namespace {

// Moves a camera of orientation T's rotation back along its optical axis
// from `centre` until all eight corners of the box [lo, hi] project inside
// the image with a small margin.
Eigen::Matrix4d fit_box(Eigen::Matrix4d T, const Eigen::Vector3d& centre, const Eigen::Vector3d& lo,
                        const Eigen::Vector3d& hi, const PinholeCamera& cam) {
  constexpr double kMargin = 1.06;
  const double tan_h = 0.5 * cam.width / cam.fx / kMargin, tan_v = 0.5 * cam.height / cam.fy / kMargin;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  double back = 0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                                 (k & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d q = R.transpose() * (corner - centre);
    // Camera at centre - back * axis sees the corner at (q.x, q.y, q.z + back).
    back = std::max({back, std::abs(q.x()) / tan_h - q.z(), std::abs(q.y()) / tan_v - q.z()});
  }
  T.topRightCorner<3, 1>() = centre - back * R.col(2);
  return T;
}

}  // namespace

Eigen::Matrix4d default_mesh_view(const TriangleMesh& mesh, const PinholeCamera& cam,
                                  MeshView view) {
  check_mesh(mesh, "view mesh");
  cam.validate("view camera");
  if (mesh.num_vertices() == 0) throw Error("default mesh view: the mesh has no vertices");
  const torch::Tensor v = mesh.vertices.to(torch::kFloat64);
  const torch::Tensor lo_t = std::get<0>(v.min(0)).contiguous();
  const torch::Tensor hi_t = std::get<0>(v.max(0)).contiguous();
  const Eigen::Vector3d lo = Eigen::Map<const Eigen::Vector3d>(lo_t.data_ptr<double>());
  const Eigen::Vector3d hi = Eigen::Map<const Eigen::Vector3d>(hi_t.data_ptr<double>());
  const Eigen::Vector3d centre = 0.5 * (lo + hi);

  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (view == MeshView::kTop) {
    // Camera x = world +x, camera y (image down) = world -y, looking down -z.
    T.topLeftCorner<3, 3>() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  } else {
    // 45 degrees above the horizon, azimuth 30 degrees from the -y side.
    const double az = -M_PI / 2 - M_PI / 6, el = M_PI / 4;
    const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
    T = synth::look_at_cam(centre + dir, centre);
  }
  return fit_box(T, centre, lo, hi, cam);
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
