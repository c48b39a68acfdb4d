#include "slam/baselines/tsdf_fusion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/data/synth_dataset.h"
#include "core/geometry/eigen_bridge.h"
#include "core/mesh/mesh_metrics.h"
#include "core/synth/trajectory.h"

namespace higs {
namespace {

TsdfFusionConfig config_with(double voxel) {
  TsdfFusionConfig c;
  c.voxel_size_m = voxel;
  c.truncation_voxels = 4;
  return c;
}

// Exact depth (camera z) of a sphere of radius r at the origin seen from
// T_world_cam; 0 where the pixel ray misses it.
torch::Tensor sphere_depth(const PinholeCamera& cam, const Eigen::Matrix4d& T, double r) {
  const torch::Tensor dirs_cam = cam.ray_directions().view({-1, 3}).to(torch::kFloat64);
  const torch::Tensor R = to_tensor(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  const torch::Tensor d = torch::matmul(dirs_cam, R.t());  // world, camera z = 1
  const Eigen::Vector3d o = T.topRightCorner<3, 1>();
  const torch::Tensor ot = torch::tensor({o.x(), o.y(), o.z()}, torch::kFloat64);
  // |o + t d|^2 = r^2: a t^2 + 2 b t + c = 0, nearest root.
  const torch::Tensor a = (d * d).sum(1), b = (d * ot).sum(1);
  const double c = o.squaredNorm() - r * r;
  const torch::Tensor disc = b * b - a * c;
  const torch::Tensor t = (-b - torch::sqrt(disc.clamp_min(0))) / a;
  return torch::where(disc > 0, t, torch::zeros_like(t))
      .to(torch::kFloat32)
      .view({cam.height, cam.width});
}

// One 64x48 frame of a wall 2 m in front of the camera (identity pose).
Frame plane_frame() {
  Frame f;
  f.camera = PinholeCamera::from_fov(64, 48, 60);
  f.depth = torch::full({48, 64}, 2.0f);
  return f;
}

TEST(TsdfFusion, FrontoParallelPlaneAtTheMeasuredDepth) {
  const TsdfFusionConfig c = config_with(0.05);
  const TsdfVolume vol = fuse_frames({plane_frame()}, c);
  const auto d = vol.dims();
  EXPECT_EQ(vol.memory_bytes(), 8 * d[0] * d[1] * d[2]);
  EXPECT_EQ(vol.frames_integrated(), 1);
  const TriangleMesh mesh = vol.extract_mesh();
  ASSERT_GT(mesh.num_faces(), 100);
  const torch::Tensor z = mesh.vertices.select(1, 2);
  EXPECT_LT((z - 2.0f).abs().max().item<float>(), 0.1f * 0.05f);
  // Behind the band nothing was observed.
  EXPECT_EQ((vol.weight() > 0).sum().item<int64_t>() < d[0] * d[1] * d[2], true);
}

TEST(TsdfFusion, BlockSparseMemoryCountsTheBlocksOfTheBand) {
  const TsdfFusionConfig c = config_with(0.05);
  const TsdfVolume vol = fuse_frames({plane_frame()}, c);
  // Slow reference: the distinct 8^3 block indices of fused voxels inside the band.
  const torch::Tensor in_band =
      (vol.weight() > 0).logical_and(vol.tsdf().abs() < 0.999 * c.truncation_m());
  const torch::Tensor blocks = torch::div(in_band.nonzero(), 8, "floor");
  const int64_t expected = std::get<0>(torch::unique_dim(blocks, 0)).size(0);
  ASSERT_GT(expected, 0);
  EXPECT_EQ(vol.allocated_blocks(), expected);
  // Whole blocks: on a box this small the partial blocks at its faces make
  // the block-sparse figure larger than the dense one.
  EXPECT_EQ(vol.block_sparse_memory_bytes(), expected * 512 * 8);
}

TEST(TsdfFusion, SphereFromSixViewsWithinHalfAVoxel) {
  const PinholeCamera cam = PinholeCamera::from_fov(160, 120, 60);
  const double r = 0.5;
  std::vector<Frame> frames;
  for (int i = 0; i < 6; ++i) {
    const double az = i * M_PI / 3, el = (i % 2 ? 0.5 : -0.4);
    const Eigen::Vector3d eye(1.6 * std::cos(el) * std::cos(az), 1.6 * std::cos(el) * std::sin(az),
                              1.6 * std::sin(el));
    Frame f;
    f.index = i;
    f.camera = cam;
    f.T_world_sensor = synth::look_at_cam(eye, Eigen::Vector3d::Zero());
    f.depth = sphere_depth(cam, f.T_world_sensor, r);
    frames.push_back(f);
  }
  const double voxel = 0.02;
  const TsdfVolume vol = fuse_frames(frames, config_with(voxel));
  const TriangleMesh mesh = vol.extract_mesh();
  ASSERT_GT(mesh.num_faces(), 1000);
  const torch::Tensor err = (mesh.vertices.norm(2, 1) - static_cast<float>(r)).abs();
  EXPECT_LT(err.mean().item<float>(), 0.25 * voxel);
  EXPECT_LT(err.quantile(0.95).item<float>(), 1.0 * voxel);
}

TEST(TsdfFusion, SyntheticRoomWithinAboutAVoxelOfTheGroundTruth) {
  SynthDatasetConfig sc;
  sc.seed = 11;
  sc.frames = 24;
  sc.features = false;
  sc.utterances = false;
  sc.render.width = 80;
  sc.render.height = 60;
  const SynthDataset ds(sc);
  std::vector<Frame> frames;
  std::vector<torch::Tensor> observed;
  for (int64_t i = 0; i < ds.size(); ++i) {
    frames.push_back(ds.frame(i));
    const Frame& f = frames.back();
    const torch::Tensor p = f.camera.unproject(f.depth);
    const Eigen::Matrix3d R = f.T_world_sensor.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = f.T_world_sensor.topRightCorner<3, 1>();
    observed.push_back(torch::matmul(p, to_tensor(R, torch::kFloat32).t()) +
                       torch::tensor({t.x(), t.y(), t.z()}, torch::kFloat32));
  }
  const double voxel = 0.1;
  const TsdfVolume vol = fuse_frames(frames, config_with(voxel));
  const TriangleMesh mesh = vol.extract_mesh();
  ASSERT_GT(mesh.num_faces(), 500);
  MeshMetricsConfig mc;
  mc.num_samples = 100000;
  const ReconstructionMetrics m =
      evaluate_mesh_observed(mesh, *ds.ground_truth()->mesh, mc, torch::cat(observed));
  EXPECT_LT(m.accuracy_m, 0.5 * voxel) << m.to_json().dump();
  EXPECT_LT(m.chamfer_l1_m, 1.0 * voxel) << m.to_json().dump();
  EXPECT_GT(m.fscore, 0.7) << m.to_json().dump();
}

TEST(TsdfFusion, ConfigAndErrors) {
  const TsdfFusionConfig c = TsdfFusionConfig::from_json(Json{{"voxel_size_m", 0.1}}, "tsdf");
  EXPECT_DOUBLE_EQ(c.truncation_m(), 0.4);
  EXPECT_EQ(TsdfFusionConfig::from_json(c.to_json(), "tsdf").to_json(), c.to_json());
  EXPECT_THROW(TsdfFusionConfig::from_json(Json{{"voxel", 0.1}}, "tsdf"), Error);
  EXPECT_THROW(TsdfFusionConfig::from_json(Json{{"voxel_size_m", -1}}, "tsdf"), Error);
  TsdfFusionConfig tiny = config_with(0.001);
  tiny.max_voxels = 1000;
  EXPECT_THROW(TsdfVolume(tiny, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()), Error);
  Frame empty;
  empty.camera = PinholeCamera::from_fov(8, 6, 60);
  empty.depth = torch::zeros({6, 6});
  TsdfVolume vol(config_with(0.1), Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  EXPECT_THROW(vol.integrate(empty), Error);  // depth size differs from the camera
  EXPECT_THROW(fuse_frames({}, config_with(0.1)), Error);
}

}  // namespace
}  // namespace higs
