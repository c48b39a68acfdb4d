// Ray casting, RGB-D rendering, depth noise, trajectories and the mesh of the
// synthetic world.
#include <gtest/gtest.h>

#include <cmath>

#include "core/synth/mesh.h"
#include "core/synth/random.h"
#include "core/synth/raycast.h"
#include "core/synth/render.h"
#include "core/synth/scene.h"
#include "core/synth/sdf.h"
#include "core/synth/trajectory.h"

namespace higs::synth {
namespace {

// Random rays from free-space origins (scene SDF > 0.05).
void random_rays(const SynthGeometry& g, int n, uint64_t seed, torch::Tensor& o, torch::Tensor& d) {
  Rng rng(seed);
  std::vector<float> ov, dv;
  const Eigen::Vector3d lo = g.free_box_min[0], hi = g.free_box_max[0];
  while (static_cast<int>(ov.size()) < 3 * n) {
    const Eigen::Vector3d x(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()), rng.uniform(lo.z(), hi.z()));
    const torch::Tensor xt = torch::tensor({static_cast<float>(x.x()), static_cast<float>(x.y()),
                                            static_cast<float>(x.z())}).view({1, 3});
    if (geometry_sdf(g, xt)[0].item<float>() < 0.05f) continue;
    Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    v.normalize();
    for (int k = 0; k < 3; ++k) {
      ov.push_back(xt[0][k].item<float>());
      dv.push_back(static_cast<float>(v[k]));
    }
  }
  o = torch::tensor(ov).view({n, 3});
  d = torch::tensor(dv).view({n, 3});
}

TEST(SynthRaycast, HitsLieOnTheSdfZeroSetAndRaysStartFree) {
  for (uint64_t seed : {3u, 4u, 5u}) {
    const IndoorScene s = generate_indoor_scene(seed);
    const SynthGeometry g = make_indoor_geometry(s);
    torch::Tensor o, d;
    random_rays(g, 2000, seed, o, d);
    const RayHits h = RayCaster(g).cast(o, d);
    ASSERT_TRUE(torch::isfinite(h.t).all().item<bool>()) << "closed rooms: every ray hits";
    const torch::Tensor hit = o + h.t.unsqueeze(1) * d;
    EXPECT_LT(geometry_sdf(g, hit).abs().max().item<float>(), 2e-4f);
    // Before the hit the ray is in free space.
    for (double f : {0.1, 0.5, 0.9, 0.99}) {
      const torch::Tensor before = o + (f * h.t).unsqueeze(1) * d;
      EXPECT_GT(geometry_sdf(g, before).min().item<float>(), -1e-5f) << f;
    }
    // Normals face the ray origin and are unit length.
    EXPECT_LT((h.normal * d).sum(1).max().item<float>(), 1e-6f);
    EXPECT_NEAR(h.normal.norm(2, 1).min().item<float>(), 1.0f, 1e-5);
    EXPECT_GT((h.instance >= 0).sum().item<int64_t>(), 20);
    EXPECT_GT((h.instance == kFloor).sum().item<int64_t>(), 100);
  }
}

TEST(SynthRaycast, AccelerationsAgreeWithBruteForce) {
  const IndoorScene s = generate_indoor_scene(21);
  const SynthGeometry g = make_indoor_geometry(s);
  torch::Tensor o, d;
  random_rays(g, 3000, 2, o, d);
  const RayHits ref = RayCaster(g, RayAccel::kBruteForce).cast(o, d);
  for (RayAccel a : {RayAccel::kAabbCulling, RayAccel::kBvh}) {
    const RayHits h = RayCaster(g, a).cast(o, d);
    EXPECT_TRUE(torch::equal(h.t, ref.t));
    EXPECT_TRUE(torch::equal(h.instance, ref.instance));
    EXPECT_TRUE(torch::equal(h.normal, ref.normal));
  }
}

TEST(SynthRender, DeterministicBytesAndSeedsMatter) {
  const IndoorScene s = generate_indoor_scene(7);
  TrajectoryConfig tc;
  tc.num_poses = 3;
  const Trajectory traj = generate_trajectory(s, tc, 7);
  const RgbdRenderer r(s);
  const Frame a = r.render(traj.T_world_cam[1], 1, traj.timestamps_s[1]);
  const Frame b = RgbdRenderer(generate_indoor_scene(7)).render(traj.T_world_cam[1], 1, traj.timestamps_s[1]);
  EXPECT_TRUE(torch::equal(a.depth, b.depth));
  EXPECT_TRUE(torch::equal(a.rgb, b.rgb));
  EXPECT_TRUE(torch::equal(a.instance, b.instance));
  EXPECT_EQ(a.depth.sizes().vec(), (std::vector<int64_t>{240, 320}));
  EXPECT_EQ(a.rgb.sizes().vec(), (std::vector<int64_t>{240, 320, 3}));
  EXPECT_EQ(a.rgb.scalar_type(), torch::kUInt8);
  EXPECT_EQ(a.instance.scalar_type(), torch::kInt32);
  EXPECT_NEAR(a.camera.fx, 160.0 / std::tan(M_PI / 6), 1e-9);
  EXPECT_GT((a.depth > 0).sum().item<int64_t>(), 240 * 320 / 2);
  // Another frame index draws other noise; the clean geometry is the same.
  const Frame c = r.render(traj.T_world_cam[1], 2, 0.0);
  EXPECT_FALSE(torch::equal(a.depth, c.depth));
  EXPECT_TRUE(torch::equal(a.instance, c.instance));
  RgbdRenderConfig other;
  other.noise_seed = 99;
  EXPECT_FALSE(torch::equal(a.depth, RgbdRenderer(s, other).render(traj.T_world_cam[1], 1).depth));
  const IndoorScene s2 = generate_indoor_scene(8);
  EXPECT_FALSE(torch::equal(a.instance, RgbdRenderer(s2).render(traj.T_world_cam[1], 1).instance));
}

TEST(SynthRender, CleanDepthMatchesRayLengthAndInstances) {
  const IndoorScene s = generate_indoor_scene(11);
  RgbdRenderConfig cfg;
  cfg.noise.enabled = false;
  cfg.width = 64;
  cfg.height = 48;
  const RgbdRenderer r(s, cfg);
  TrajectoryConfig tc;
  tc.num_poses = 5;
  const Trajectory traj = generate_trajectory(s, tc, 1);
  const Frame f = r.render(traj.T_world_cam[2], 2);
  EXPECT_TRUE(torch::equal(f.depth, r.render_clean_depth(traj.T_world_cam[2])));
  // Back-project the depth to world points: they lie on the surfaces.
  const PinholeCamera& cam = f.camera;
  std::vector<float> pts;
  const Eigen::Matrix4d T = f.T_world_sensor;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const float z = f.depth[v][u].item<float>();
      if (z <= 0) continue;
      const Eigen::Vector4d pc((u - cam.cx) / cam.fx * z, (v - cam.cy) / cam.fy * z, z, 1.0);
      const Eigen::Vector4d pw = T * pc;
      for (int k = 0; k < 3; ++k) pts.push_back(static_cast<float>(pw[k]));
    }
  }
  const torch::Tensor p = torch::tensor(pts).view({-1, 3});
  EXPECT_LT(scene_sdf(s, p).abs().max().item<float>(), 1e-3f);
  const auto ids = std::get<0>(at::_unique(f.instance));
  EXPECT_GE(ids.numel(), 3);
}

// A plane seen head-on at distance z: measured std against sigma(z).
double plane_noise_std(double z, const DepthNoiseConfig& noise, uint64_t seed) {
  const int W = 160, H = 120;
  torch::Tensor depth = torch::full({H, W}, static_cast<float>(z));
  const torch::Tensor cos_inc = torch::ones({H, W});
  apply_depth_noise(depth, cos_inc, noise, 0.1, 20.0, seed);
  const torch::Tensor valid = depth > 0;
  const torch::Tensor e = depth.masked_select(valid) - static_cast<float>(z);
  return e.std().item<double>();
}

TEST(SynthDepthNoise, StdFollowsQuadraticModel) {
  DepthNoiseConfig n;
  n.quantize_mm = false;
  n.holes_per_frame = 3;
  for (double z : {0.8, 1.5, 2.5, 3.5, 4.5}) {
    const double expected = n.sigma_a_m + n.sigma_b_per_m * (z - n.sigma_z0_m) * (z - n.sigma_z0_m);
    EXPECT_NEAR(plane_noise_std(z, n, 17), expected, 0.03 * expected) << z;
  }
  // a + b z^2 when z0 = 0.
  n.sigma_z0_m = 0;
  n.sigma_a_m = 0.002;
  n.sigma_b_per_m = 0.004;
  EXPECT_NEAR(plane_noise_std(3.0, n, 1), 0.002 + 0.004 * 9, 0.03 * 0.038);
}

TEST(SynthDepthNoise, DropoutAtEdgesHolesAndRange) {
  DepthNoiseConfig n;
  n.edge_dropout_prob = 1.0;
  n.holes_per_frame = 0;
  torch::Tensor depth = torch::full({20, 20}, 2.0f);
  depth.narrow(1, 10, 10).fill_(3.0f);  // a step at column 10
  depth[0][0] = 9.0f;                   // beyond max range
  apply_depth_noise(depth, torch::Tensor(), n, 0.3, 8.0, 3);
  EXPECT_EQ(depth[5][9].item<float>(), 0.0f);
  EXPECT_EQ(depth[5][10].item<float>(), 0.0f);
  EXPECT_GT(depth[5][4].item<float>(), 1.9f);
  EXPECT_EQ(depth[0][0].item<float>(), 0.0f);
  // Millimetre quantisation.
  const float v = depth[5][4].item<float>() * 1000.0f;
  EXPECT_NEAR(v, std::round(v), 1e-3);
  n.holes_per_frame = 5;
  n.hole_min_radius_px = 3;
  n.hole_max_radius_px = 3;
  torch::Tensor flat = torch::full({100, 100}, 2.0f);
  apply_depth_noise(flat, torch::Tensor(), n, 0.3, 8.0, 4);
  EXPECT_GT((flat == 0).sum().item<int64_t>(), 20);
  // Grazing incidence drops.
  torch::Tensor g = torch::full({4, 4}, 2.0f);
  n.holes_per_frame = 0;
  apply_depth_noise(g, torch::full({4, 4}, 0.05f), n, 0.3, 8.0, 5);
  EXPECT_EQ((g > 0).sum().item<int64_t>(), 0);
}

TEST(SynthTrajectory, ClearSmoothAndTimed) {
  for (uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    const IndoorScene s = generate_indoor_scene(seed);
    for (const std::string type : {"room_tour", "look_around"}) {
      TrajectoryConfig tc;
      tc.type = type;
      tc.num_poses = 200;
      const Trajectory t = generate_trajectory(s, tc, seed);
      ASSERT_EQ(t.size(), 200u);
      torch::Tensor c = torch::empty({200, 3});
      double prev_turn = -1.0;
      for (size_t i = 0; i < t.size(); ++i) {
        const Eigen::Matrix4d& T = t.T_world_cam[i];
        for (int k = 0; k < 3; ++k) c[i][k] = T(k, 3);
        EXPECT_NEAR(t.timestamps_s[i], i / 30.0, 1e-12);
        const Eigen::Matrix3d R = T.topLeftCorner(3, 3);
        EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
        EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
        EXPECT_GE(T(2, 3), tc.min_height_m - 1e-9);
        EXPECT_LE(T(2, 3), tc.max_height_m + 1e-9);
        if (i > 0) {
          const Eigen::Matrix4d& P = t.T_world_cam[i - 1];
          const double step = (T.col(3) - P.col(3)).norm();
          const double turn = std::acos(std::min(1.0, T.col(2).head(3).dot(P.col(2).head(3))));
          EXPECT_LT(step, 0.2) << type;
          // At most ~7 deg per frame, and smooth: the turn rate changes gently.
          EXPECT_LT(turn, 0.12) << type;
          if (prev_turn >= 0) {
            EXPECT_LT(std::abs(turn - prev_turn), 0.02) << type;
          }
          prev_turn = turn;
        }
      }
      EXPECT_GE(scene_sdf(s, c).min().item<float>(), tc.clearance_m) << type << " seed " << seed;
    }
  }
}

TEST(SynthMesh, VerticesOnSurfacesAndOutwardFaces) {
  const IndoorScene s = generate_indoor_scene(13);
  const SynthGeometry g = make_indoor_geometry(s);
  const TriangleMesh m = geometry_mesh(g);
  ASSERT_GT(m.num_faces(), 100);
  EXPECT_EQ(geometry_mesh_face_labels(g).size(0), m.num_faces());
  EXPECT_EQ(m.colors.scalar_type(), torch::kUInt8);
  EXPECT_LT(m.faces.max().item<int64_t>(), m.num_vertices());
  // Every vertex is on a surface or inside a solid (parts overlap), never in free space.
  EXPECT_LT(geometry_sdf(g, m.vertices).max().item<float>(), 1e-5f);
  // Face winding agrees with the stored normals.
  const torch::Tensor v0 = m.vertices.index_select(0, m.faces.select(1, 0));
  const torch::Tensor v1 = m.vertices.index_select(0, m.faces.select(1, 1));
  const torch::Tensor v2 = m.vertices.index_select(0, m.faces.select(1, 2));
  const torch::Tensor fn = torch::cross(v1 - v0, v2 - v0, 1);
  const torch::Tensor vn = m.normals.index_select(0, m.faces.select(1, 0));
  EXPECT_GT((fn * vn).sum(1).min().item<float>(), 0.0f);
}

}  // namespace
}  // namespace higs::synth
