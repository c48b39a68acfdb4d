#include "core/mesh/mesh_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/mesh/marching_cubes.h"
#include "core/mesh/mesh_ops.h"
#include "core/mesh/mesh_sampling.h"
#include "core/io/ply_io.h"
#include "support/test_util.h"

namespace higs {
namespace {

TriangleMesh sphere_mesh(double radius, double voxel) {
  MarchingCubesConfig c;
  c.voxel_size_m = voxel;
  const double b = radius + 2 * voxel;
  return extract_mesh(
      [radius](const torch::Tensor& p) {
        return SdfBatch{p.norm(2, 1) - static_cast<float>(radius), {}};
      },
      Eigen::Vector3d::Constant(-b - 0.0123), Eigen::Vector3d::Constant(b), c);
}

// Rows of three coordinates -> [N,3] float32.
torch::Tensor points(std::vector<float> xyz) {
  const auto n = static_cast<int64_t>(xyz.size() / 3);
  return torch::tensor(xyz, torch::kFloat32).view({n, 3});
}

TEST(MeshMetrics, KdTreeMatchesBruteForce) {
  torch::manual_seed(11);
  const auto targets = torch::rand({3000, 3}) * 2 - 1;
  const auto queries = torch::rand({1000, 3}) * 3 - 1.5;
  const auto fast = nearest_neighbor_distances(queries, targets);
  const auto brute = std::get<0>(torch::cdist(queries.to(torch::kFloat64),
                                              targets.to(torch::kFloat64)).min(1));
  EXPECT_TRUE(torch::allclose(fast.to(torch::kFloat64), brute, 0, 1e-6));
  // Empty targets: every query is infinitely far.
  const auto none = nearest_neighbor_distances(queries, torch::zeros({0, 3}));
  EXPECT_TRUE(torch::isinf(none).all().item<bool>());
}

TEST(MeshMetrics, IdenticalSetsScorePerfectly) {
  torch::manual_seed(1);
  const auto p = torch::rand({2000, 3});
  const auto r = compare_point_sets(p, p);
  EXPECT_EQ(r.accuracy_m, 0);
  EXPECT_EQ(r.completeness_m, 0);
  EXPECT_EQ(r.chamfer_l1_m, 0);
  EXPECT_EQ(r.precision, 1);
  EXPECT_EQ(r.recall, 1);
  EXPECT_EQ(r.fscore, 1);
  EXPECT_EQ(r.num_gt_evaluated, 2000);
}

TEST(MeshMetrics, KnownFScoreCases) {
  // gt: 4 points on a line; pred: 2 of them exactly, 2 far away.
  const auto gt = points({0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0});
  const auto pred = points({0, 0, 0, 1, 0, 0, 10, 0, 0, 20, 0, 0});
  const auto r = compare_point_sets(pred, gt, 0.05);
  EXPECT_DOUBLE_EQ(r.precision, 0.5);  // 2 of 4 pred points are on gt
  EXPECT_DOUBLE_EQ(r.recall, 0.5);     // gt points 2 and 3 are 1 and 2 m from pred
  EXPECT_DOUBLE_EQ(r.fscore, 0.5);
  EXPECT_NEAR(r.accuracy_m, (0 + 0 + 7 + 17) / 4.0, 1e-6);
  EXPECT_NEAR(r.completeness_m, (0 + 0 + 1 + 2) / 4.0, 1e-6);
  EXPECT_NEAR(r.chamfer_l1_m, 0.5 * (6.0 + 0.75), 1e-6);
  // Precision 1, recall 1/4 -> F = 2 * 0.25 / 1.25 = 0.4.
  const auto one = points({1, 0, 0});
  const auto r2 = compare_point_sets(one, gt, 0.05);
  EXPECT_DOUBLE_EQ(r2.precision, 1.0);
  EXPECT_DOUBLE_EQ(r2.recall, 0.25);
  EXPECT_NEAR(r2.fscore, 0.4, 1e-12);
  // The threshold is strict: a point exactly 1 m away is not within 1 m
  // but is within 1.5 m.
  EXPECT_DOUBLE_EQ(compare_point_sets(one, gt, 1.0).recall, 0.25);
  EXPECT_DOUBLE_EQ(compare_point_sets(one, gt, 1.5).recall, 0.75);
  // The mask restricts completeness / recall to gt points 0 and 1.
  const auto mask = torch::tensor({true, true, false, false});
  const auto r3 = compare_point_sets(pred, gt, 0.05, mask);
  EXPECT_EQ(r3.num_gt_evaluated, 2);
  EXPECT_DOUBLE_EQ(r3.recall, 1.0);
  EXPECT_DOUBLE_EQ(r3.completeness_m, 0.0);
  EXPECT_DOUBLE_EQ(r3.precision, 0.5);  // accuracy side unchanged
  // An empty prediction scores zero, distances are reported as null.
  const auto empty = compare_point_sets(torch::zeros({0, 3}), gt);
  EXPECT_EQ(empty.fscore, 0);
  EXPECT_TRUE(empty.to_json()["chamfer_l1_m"].is_null());
}

TEST(MeshMetrics, ShiftedSphereChamferIsTheShift) {
  const auto mesh = sphere_mesh(0.5, 0.02);
  MeshMetricsConfig c;
  c.num_samples = 50000;
  c.threshold_m = 0.05;
  // Identical meshes: only the spacing of two independent sample sets
  // remains (50k samples on 3.1 m^2: about 4 mm).
  const auto same = evaluate_mesh(mesh, mesh, c);
  EXPECT_LT(same.chamfer_l1_m, 0.006);
  EXPECT_GT(same.fscore, 0.999);
  // A radial shift of s between two concentric spheres: every point is
  // exactly s from the other surface.
  const double s = 0.03;
  TriangleMesh bigger = mesh;
  bigger.vertices = mesh.vertices * static_cast<float>((0.5 + s) / 0.5);
  const auto r = evaluate_mesh(bigger, mesh, c);
  EXPECT_NEAR(r.accuracy_m, s, 0.003);
  EXPECT_NEAR(r.completeness_m, s, 0.003);
  EXPECT_NEAR(r.chamfer_l1_m, s, 0.003);
  EXPECT_GT(r.fscore, 0.99);  // 3 cm < 5 cm
  c.threshold_m = 0.01;
  EXPECT_LT(evaluate_mesh(bigger, mesh, c).fscore, 0.01);
  // A rigid translation t: mean distance between a sphere and its shifted
  // copy is below |t| but of the same order, and grows with it.
  TriangleMesh moved = mesh;
  moved.vertices = mesh.vertices + torch::tensor({0.05f, 0.f, 0.f});
  c.threshold_m = 0.05;
  const auto m1 = evaluate_mesh(moved, mesh, c);
  EXPECT_GT(m1.chamfer_l1_m, 0.02);
  EXPECT_LT(m1.chamfer_l1_m, 0.05);
}

TEST(MeshMetrics, RegionRestrictsCompleteness) {
  // The prediction covers only the lower half of the sphere; measured only
  // where it was observed, completeness is perfect again.
  const auto mesh = sphere_mesh(0.5, 0.02);
  MeshMetricsConfig c;
  c.num_samples = 40000;
  const auto all = sample_surface(mesh, 40000, 5).points;
  const auto lower = all.index({all.select(1, 2) < 0});
  TriangleMesh half;
  half.vertices = lower;  // a point cloud, used as is
  const auto full = evaluate_mesh(half, mesh, c);
  EXPECT_GT(full.recall, 0.45);  // the lower half plus a threshold-wide band
  EXPECT_LT(full.recall, 0.62);
  c.region_radius_m = 0.02;
  const auto observed = evaluate_mesh_observed(half, mesh, c, lower);
  EXPECT_GT(observed.recall, 0.99);
  EXPECT_LT(observed.num_gt_evaluated, 0.56 * observed.num_gt_points);
  EXPECT_NEAR(observed.precision, full.precision, 1e-12);
  // The callback form gives the same numbers.
  const auto cb = evaluate_mesh(half, mesh, c, [](const torch::Tensor& p) {
    return p.select(1, 2) < 0;
  });
  EXPECT_GT(cb.recall, 0.99);
}

TEST(MeshMetrics, SamplingIsUniformByArea) {
  // Two triangles, the second 3x the area of the first.
  TriangleMesh m;
  m.vertices = points({0, 0, 0, 1, 0, 0, 0, 1, 0, 10, 0, 0, 13, 0, 0, 10, 1, 0});
  m.faces = torch::tensor({0, 1, 2, 3, 4, 5}, torch::kInt64).view({2, 3});
  const auto s = sample_surface(m, 40000, 3);
  const double frac = s.face_ids.eq(1).to(torch::kFloat64).mean().item<double>();
  EXPECT_NEAR(frac, 0.75, 0.01);
  // Points lie inside their triangles: first triangle x + y <= 1.
  const auto first = s.points.index({s.face_ids.eq(0)});
  EXPECT_LE((first.select(1, 0) + first.select(1, 1)).max().item<float>(), 1.0f + 1e-6f);
  EXPECT_GE(first.min().item<float>(), 0.0f);
  // Mean of uniform samples is the centroid (1/3, 1/3).
  EXPECT_NEAR(first.select(1, 0).mean().item<double>(), 1.0 / 3, 0.01);
  // Same seed, same samples; other seed, other samples.
  EXPECT_TRUE(torch::equal(sample_surface(m, 100, 3).points, sample_surface(m, 100, 3).points));
  EXPECT_FALSE(torch::equal(sample_surface(m, 100, 3).points, sample_surface(m, 100, 4).points));
}

TEST(MeshMetrics, ConfigJson) {
  const auto c = MeshMetricsConfig::from_json(Json{{"threshold_m", 0.1}, {"seed", 4}}, "eval");
  EXPECT_DOUBLE_EQ(c.threshold_m, 0.1);
  EXPECT_EQ(MeshMetricsConfig::from_json(c.to_json(), "eval").to_json(), c.to_json());
  EXPECT_THROW(MeshMetricsConfig::from_json(Json{{"thresh", 0.1}}, "eval"), Error);
  EXPECT_THROW(MeshMetricsConfig::from_json(Json{{"num_samples", 0}}, "eval"), Error);
  const auto j = compare_point_sets(torch::zeros({1, 3}), torch::zeros({1, 3})).to_json();
  EXPECT_EQ(j["fscore"], 1.0);
  EXPECT_TRUE(j.contains("accuracy_m") && j.contains("completeness_m"));
}

TEST(MeshMetrics, ZipperBunnyAgainstItsDecimation) {
  HIGS_REQUIRE_DATA(dir, "stanford-bunny");
  const auto fine = read_ply(dir + "/reconstruction/bun_zipper.ply");
  const auto coarse = read_ply(dir + "/reconstruction/bun_zipper_res4.ply");
  MeshMetricsConfig c;
  c.num_samples = 50000;
  c.threshold_m = 0.005;
  const auto r = evaluate_mesh(coarse, fine, c);
  // Decimation to ~1/40 of the vertices moves the surface by about a millimetre.
  EXPECT_GT(r.chamfer_l1_m, 1e-4);
  EXPECT_LT(r.chamfer_l1_m, 3e-3);
  EXPECT_GT(r.fscore, 0.9);
}

}  // namespace
}  // namespace higs
