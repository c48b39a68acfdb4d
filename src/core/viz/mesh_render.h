// Software rasteriser for triangle meshes: a z-buffer over pixel centres,
// Lambert shading (flat, or with interpolated vertex normals) with a headlight (plus a weaker key light fixed to
// the camera, for relief), optional per-vertex colours. Used for the mesh
// pictures of `higs_infer render` and the demo; CPU only, parallel over
// triangles (depth test through one atomic 64-bit key per pixel: depth bits
// above, face index below, so the result does not depend on the order).
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/sensor/camera.h"
#include "core/base/config.h"
#include "core/mesh/mesh.h"

namespace higs {

struct MeshRenderConfig {
  int width = 640;
  int height = 480;
  double hfov_deg = 60.0;     // camera of the default views
  double near_m = 0.01;       // triangles with a vertex closer than this are skipped
  double ambient = 0.25;      // shade = ambient + headlight |n.v| + key max(0, n.l)
  double headlight = 0.60;
  double key_light = 0.15;    // light from the upper left of the image
  bool vertex_colors = true;  // use mesh.colors when present
  // Skip faces seen from behind (normal (b - a) x (c - a) pointing away from
  // the camera). Marching-cubes faces point into free space, so a room seen
  // from outside shows its floor and far walls through the culled ceiling
  // and near walls.
  bool cull_back_faces = true;
  // Interpolate mesh.normals across faces when present (smooth shading);
  // otherwise, or when false, each face is shaded with its own normal.
  bool smooth_normals = true;
  std::vector<double> base_rgb{0.78, 0.78, 0.80};      // surface colour without vertex colours
  std::vector<double> background_rgb{1.0, 1.0, 1.0};

  static MeshRenderConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
  PinholeCamera camera() const;  // width x height with hfov_deg
};

struct MeshRender {
  cv::Mat image;        // CV_8UC3 BGR [H,W]
  torch::Tensor depth;  // [H,W] float32, camera z in metres, 0 = background
  torch::Tensor face;   // [H,W] int64, visible face index, -1 = background
};

// Renders `mesh` (vertices [V,3] float32 world, faces [F,3] int64, colors
// [V,3] uint8 optional) seen by `camera` at pose T_world_cam (OpenCV camera:
// x right, y down, z forward). Both sides of a triangle are drawn unless
// config.cull_back_faces.
MeshRender render_mesh(const TriangleMesh& mesh, const PinholeCamera& camera,
                       const Eigen::Matrix4d& T_world_cam, const MeshRenderConfig& config);

enum class MeshView { kTop, kOblique };

// A pose that shows the whole mesh's bounding box: kTop looks straight down
// (-z) with world +x to the right and +y up in the image; kOblique looks at
// the box centre from 45 degrees above the horizon (azimuth 30 degrees from
// the -y side). The camera is as close as it can be with all eight box
// corners inside the image (and a 6 % margin).
Eigen::Matrix4d default_mesh_view(const TriangleMesh& mesh, const PinholeCamera& camera,
                                  MeshView view);

// "tx ty tz qx qy qz qw" (TUM order, T_world_cam) -> 4x4; the quaternion is
// normalised. Throws higs::Error naming the text when it does not parse.
Eigen::Matrix4d parse_pose_string(const std::string& text);

}  // namespace higs
