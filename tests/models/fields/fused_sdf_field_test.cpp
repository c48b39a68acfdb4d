#include "models/fields/fused_sdf_field.h"

#include <gtest/gtest.h>
#include <torch/script.h>

#include "core/map/map_file.h"
#include "models/export/torchscript_export.h"
#include "models/fields/sdf_map_io.h"
#include "models/fields/sdf_map_mesh.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

// A map of two submaps: `a`'s submap and `b`'s submap (their grids and poses), one decoder.
SdfMap two_submaps(const SdfMap& a, const SdfMap& b) {
  SdfMap m = a;
  SdfField fb = b.field();
  SdfField fa = a.field();
  m.submaps.push_back({SdfField(fb->grid(), fa->decoder(), fb->T_world_submap()), b.submaps[0].observed});
  return m;
}

// The grid's box observed where x <= limit (below) or x >= limit.
HierarchicalGrid observed_up_to(const GridSpec& spec, double limit_x, bool below) {
  return test::observed_where(spec, [=](const Eigen::Vector3d& v) {
    return below ? v.x() <= limit_x + 1e-9 : v.x() >= limit_x - 1e-9;
  });
}

TEST(FusedSdfField, TwoIdenticalSubmapsEqualOne) {
  const SdfMap one = test::random_map(false, test::tilted_pose(), 3);
  const SdfMap two = two_submaps(one, one);
  const auto pts = test::probe_points(one, 3000, 4);
  torch::NoGradGuard no_grad;
  const auto h1 = one.fused()->forward(pts);
  const auto h2 = two.fused()->forward(pts);
  EXPECT_TRUE(torch::equal(h1, one.field()->forward(pts)));
  EXPECT_TRUE(torch::allclose(h1, h2, 1e-6, 1e-6));
  // The same mesh, too (identity pose: both lattices coincide).
  const SdfMap sphere = test::sphere_map();
  MarchingCubesConfig mc;
  mc.voxel_size_m = 0.05;
  const TriangleMesh a = extract_sdf_map_mesh(sphere, mc);
  const TriangleMesh b = extract_sdf_map_mesh(two_submaps(sphere, sphere), mc);
  ASSERT_GT(a.num_faces(), 0);
  EXPECT_EQ(a.num_faces(), b.num_faces());
  EXPECT_TRUE(torch::allclose(a.vertices, b.vertices, 1e-5, 1e-5));
}

TEST(FusedSdfField, ObservedSubmapsOutweighUnobservedOnes) {
  // Two different random grids over the same box; A observed x <= 0, B x >= 0.
  SdfMap a = test::random_map(false, Eigen::Matrix4d::Identity(), 5);
  SdfMap b = test::random_map(false, Eigen::Matrix4d::Identity(), 6);
  const GridSpec spec = a.field()->grid()->spec();
  a.submaps[0].observed = observed_up_to(spec, 0.0, true);
  b.submaps[0].observed = observed_up_to(spec, 0.0, false);
  const SdfMap m = two_submaps(a, b);
  FusedSdfField f = m.fused();
  torch::NoGradGuard no_grad;
  const double lo = spec.bounds_min.x();
  const auto left = torch::tensor({{float(lo + 0.3), 0.1f, 0.2f}});
  const auto right = torch::tensor({{0.35f, 0.1f, 0.2f}});
  const auto on_seam = torch::tensor({{0.0f, 0.1f, 0.2f}});
  const auto fa = a.field()->grid()->query(left), fb = b.field()->grid()->query(right);
  EXPECT_TRUE(torch::allclose(f->features(left), fa, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(f->features(right), fb, 1e-6, 1e-6));
  // On the seam x = 0 both observe (their marked vertices meet there): the average.
  const auto both = 0.5 * (a.field()->grid()->query(on_seam) + b.field()->grid()->query(on_seam));
  const auto obs_a = a.submaps[0].observed->query(on_seam)[0][0].item<double>() > 1 - 1e-4;
  const auto obs_b = b.submaps[0].observed->query(on_seam)[0][0].item<double>() > 1 - 1e-4;
  if (obs_a && obs_b) {
    EXPECT_TRUE(torch::allclose(f->features(on_seam), both, 1e-6, 1e-6));
  }
  // Outside both boxes: zero features.
  const auto far = torch::tensor({{100.0f, 0.0f, 0.0f}});
  EXPECT_EQ(f->features(far).abs().sum().item<double>(), 0.0);
  EXPECT_FALSE(f->inside_any(far)[0].item<bool>());
}

TEST(FusedSdfField, MultiSubmapMapsRoundTripAndExport) {
  const SdfMap a = test::random_map(false, Eigen::Matrix4d::Identity(), 7);
  SdfMap b = test::random_map(true, test::tilted_pose(), 8);
  b.submaps[0].observed = observed_up_to(b.field()->grid()->spec(), 0.2, true);
  const SdfMap m = two_submaps(a, b);
  const std::string dir = test::temp_dir("fused_map");
  save_sdf_map(dir + "/m.higs", m);
  SdfField fa = a.field();
  const SdfMap back = load_sdf_map(dir + "/m.higs", fa->decoder());
  ASSERT_EQ(back.num_submaps(), 2);
  EXPECT_TRUE(back.submaps[1].field->T_world_submap().isApprox(test::tilted_pose(), 1e-12));
  EXPECT_TRUE(back.submaps[1].observed);
  const auto pts = torch::cat({test::probe_points(a, 1500, 9), test::probe_points(b, 1500, 10)});
  torch::NoGradGuard no_grad;
  const auto h = m.fused()->forward(pts);
  EXPECT_TRUE(torch::allclose(back.fused()->forward(pts), h, 1e-6, 1e-6));
  // TorchScript: one module holding both submaps, same averaging.
  export_sdf_map(m, dir + "/m.pt");
  auto ts = torch::jit::load(dir + "/m.pt");
  const auto h_ts = ts.forward({pts}).toTensor();
  const auto inside = m.fused()->inside_any(pts);  // outside every box the export answers NaN
  EXPECT_TRUE(torch::equal(torch::isnan(h_ts), inside.logical_not()));
  EXPECT_LT((h_ts - h).index({inside}).abs().max().item<double>(), 1e-5);
  const auto obs_ts = ts.get_method("observed")({pts}).toTensor();
  EXPECT_TRUE(torch::equal(obs_ts, observed_mask(m, pts)));
  EXPECT_EQ(ts.attr("num_submaps").toInt(), 2);
  // The map file names its single shared decoder once.
  const HigsMap raw = load_map(dir + "/m.higs");
  EXPECT_EQ(raw.decoders.size(), 1u);
}

}  // namespace
}  // namespace higs
