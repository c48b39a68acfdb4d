#include "core/viz/mesh_render.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"

#include "support/mesh_fixtures.h"

namespace higs {
namespace {

using test::unit_cube;

MeshRenderConfig small_config() {
  MeshRenderConfig c;
  c.width = 200;
  c.height = 160;
  return c;
}

// Looking straight down from (0.5, 0.5, 3): the top face (z = 1) at depth 2.
Eigen::Matrix4d top_pose() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.5, 0.5, 3.0);
  return T;
}

TEST(MeshRender, CubeFromAboveCoversTheProjectedSquareAtDepthTwo) {
  const MeshRenderConfig cfg = small_config();
  const PinholeCamera cam = cfg.camera();
  const MeshRender r = render_mesh(unit_cube(), cam, top_pose(), cfg);
  ASSERT_EQ(r.image.rows, 160);
  ASSERT_EQ(r.image.cols, 200);
  const double half_px = cam.fx * 0.5 / 2.0;  // half side of the top face in pixels
  const auto depth = r.depth.accessor<float, 2>();
  int64_t covered = 0, expected = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const bool inside = std::abs(u - cam.cx) <= half_px && std::abs(v - cam.cy) <= half_px;
      expected += inside;
      covered += depth[v][u] > 0;
      EXPECT_EQ(depth[v][u] > 0, inside) << u << "," << v;
      if (inside) {
        EXPECT_NEAR(depth[v][u], 2.0f, 1e-5f);
      }
    }
  }
  EXPECT_EQ(covered, expected);
  EXPECT_GT(expected, 7000);
  // Background white, the face shaded grey, visible faces are the top two (4, 5).
  EXPECT_EQ(r.image.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 255, 255));
  const cv::Vec3b mid = r.image.at<cv::Vec3b>(80, 100);
  EXPECT_LT(mid[0], 255);
  EXPECT_GT(mid[0], 100);
  const int64_t f = r.face[80][100].item<int64_t>();
  EXPECT_TRUE(f == 2 || f == 3) << f;
}

TEST(MeshRender, ObliqueDepthMatchesRayBoxIntersection) {
  const MeshRenderConfig cfg = small_config();
  const PinholeCamera cam = cfg.camera();
  const TriangleMesh cube = unit_cube();
  const Eigen::Matrix4d T = default_mesh_view(cube, cam, MeshView::kOblique);
  const MeshRender r = render_mesh(cube, cam, T, cfg);
  // Slab test per pixel: camera rays with z = 1, so the ray parameter is z.
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d o = T.topRightCorner<3, 1>();
  const auto depth = r.depth.accessor<float, 2>();
  int64_t hits = 0, disagree = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1);
      double t0 = -INFINITY, t1 = INFINITY;
      for (int a = 0; a < 3; ++a) {
        const double ta = (0 - o[a]) / d[a], tb = (1 - o[a]) / d[a];
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      }
      const bool hit = t0 <= t1 && t0 > 0;
      hits += hit;
      if (hit != (depth[v][u] > 0)) {
        ++disagree;
      } else if (hit) {
        EXPECT_NEAR(depth[v][u], t0, 1e-4 * t0) << u << "," << v;
      }
    }
  }
  EXPECT_GT(hits, 2000);  // the cube fills a good part of the view
  EXPECT_LE(disagree, hits / 100);  // only exact silhouette ties may differ
}

TEST(MeshRender, VertexColoursAndBehindCameraFaces) {
  MeshRenderConfig cfg = small_config();
  const PinholeCamera cam = cfg.camera();
  TriangleMesh cube = unit_cube();
  cube.colors = torch::zeros({8, 3}, torch::kUInt8);
  cube.colors.select(1, 0).fill_(255);  // red
  const MeshRender r = render_mesh(cube, cam, top_pose(), cfg);
  const cv::Vec3b mid = r.image.at<cv::Vec3b>(80, 100);  // BGR
  EXPECT_EQ(mid[0], 0);
  EXPECT_GT(mid[2], 100);
  // Below the cube looking down (-z): the cube is behind the camera.
  Eigen::Matrix4d away = top_pose();
  away(2, 3) = -1.0;
  const MeshRender empty = render_mesh(cube, cam, away, cfg);
  EXPECT_EQ(empty.depth.count_nonzero().item<int64_t>(), 0);
  EXPECT_EQ((empty.face >= 0).sum().item<int64_t>(), 0);
}

TEST(MeshRender, BackFacesAreCulledUnlessTwoSided) {
  MeshRenderConfig cfg = small_config();
  const PinholeCamera cam = cfg.camera();
  TriangleMesh inside_out = unit_cube();
  inside_out.faces = inside_out.faces.index_select(1, torch::tensor({0, 2, 1}));
  // Culled: the top face is seen from behind, so the view opens onto the
  // inside of the bottom face at depth 3 (the way a room shows its floor).
  const MeshRender culled = render_mesh(inside_out, cam, top_pose(), cfg);
  EXPECT_NEAR(culled.depth[80][100].item<float>(), 3.0f, 1e-5f);
  EXPECT_EQ(render_mesh(unit_cube(), cam, top_pose(), cfg).depth[80][100].item<float>(), 2.0f);
  cfg.cull_back_faces = false;
  const MeshRender r = render_mesh(inside_out, cam, top_pose(), cfg);
  EXPECT_GT(r.depth.count_nonzero().item<int64_t>(), 7000);
  // Two-sided, the nearest surface is still the top face at depth 2.
  EXPECT_NEAR(r.depth[80][100].item<float>(), 2.0f, 1e-5f);
}

TEST(MeshRender, PoseStringAndConfig) {
  const Eigen::Matrix4d T = parse_pose_string("0.5 0.5 3 1 0 0 0");
  EXPECT_TRUE(T.isApprox(top_pose(), 1e-12));
  EXPECT_THROW(parse_pose_string("1 2 3"), Error);
  EXPECT_THROW(parse_pose_string("0 0 0 0 0 0 0"), Error);
  EXPECT_THROW(parse_pose_string("0 0 0 0 0 0 1 5"), Error);
  const MeshRenderConfig c = MeshRenderConfig::from_json(Json{{"width", 32}}, "render");
  EXPECT_EQ(c.width, 32);
  EXPECT_EQ(MeshRenderConfig::from_json(c.to_json(), "render").to_json(), c.to_json());
  EXPECT_THROW(MeshRenderConfig::from_json(Json{{"widht", 32}}, "render"), Error);
  EXPECT_THROW(MeshRenderConfig::from_json(Json{{"base_rgb", {1, 2}}}, "render"), Error);
}

}  // namespace
}  // namespace higs
