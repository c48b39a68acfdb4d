#include "slam/alignment/submap_alignment.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/base/error.h"
#include "support/alignment_fixtures.h"
#include "support/room_fixtures.h"

namespace higs {
namespace {

// Room 0 split in two: submap A (world frame) over the low-x part, submap B
// over the high-x part, its frame turned 12 deg about a tilted axis.
struct TwoSubmaps {
  std::unique_ptr<SynthDataset> room = test::small_room(0, 1);
  Eigen::Vector3d lo, hi;
  Eigen::Matrix4d T_true_b = Eigen::Matrix4d::Identity();
  GridSpec spec_a, spec_b;

  TwoSubmaps() {
    const auto& v = room->ground_truth()->mesh->vertices;
    const auto vmin = std::get<0>(v.min(0)), vmax = std::get<0>(v.max(0));
    for (int a = 0; a < 3; ++a) {
      lo[a] = vmin[a].item<double>() - 0.3;
      hi[a] = vmax[a].item<double>() + 0.3;
    }
    const double mid = 0.5 * (lo.x() + hi.x());
    spec_a = GridSpec::default_sdf(lo, Eigen::Vector3d(mid + 1.0, hi.y(), hi.z()));
    const Eigen::Vector3d centre(0.5 * (mid - 1.0 + hi.x()), 0.5 * (lo.y() + hi.y()), 0.5 * (lo.z() + hi.z()));
    const Eigen::Vector3d half(0.5 * (hi.x() - mid + 1.0), 0.5 * (hi.y() - lo.y()), 0.5 * (hi.z() - lo.z()));
    spec_b = GridSpec::default_sdf(-half, half);
    T_true_b.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(12.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 0.1, 1.0).normalized()).toRotationMatrix();
    T_true_b.topRightCorner<3, 1>() = centre;
  }

  // B stored at `T_b` (its features are those of the true pose).
  SdfMap map(const Eigen::Matrix4d& T_b, torch::Dtype dtype = torch::kFloat32) const {
    const SdfDecoder decoder = test::passthrough_decoder();
    SdfMap m;
    m.submaps.push_back(test::analytic_submap(room->scene(), spec_a, Eigen::Matrix4d::Identity(), decoder, dtype));
    SdfSubmap b = test::analytic_submap(room->scene(), spec_b, T_true_b, decoder, dtype);
    m.submaps.push_back({SdfField(b.field->grid(), decoder, T_b), b.observed});
    return m;
  }
};

PoseChange error_of(const SubmapAlignmentResult& r, const Eigen::Matrix4d& truth) {
  return pose_change(truth, r.aligned.at(1));
}

TEST(SubmapAlignment, CoarseLevelAloneRecoversThePoseWithinTheCoarseVoxel) {
  const TwoSubmaps s;
  const Eigen::Matrix4d start = test::perturbed(s.T_true_b, 5.0, 0.2);
  SubmapAlignmentConfig c;
  c.levels = {1};
  c.level_iterations = {100};
  c.level_learning_rates = {1e-2};
  c.final_stage = "none";
  const auto r = align_submaps(s.map(start), c);
  const PoseChange e = error_of(r, s.T_true_b);
  EXPECT_LT(e.translation_m, 0.25) << e.rotation_deg << " deg";
  EXPECT_LT(e.rotation_deg, 2.5);
  ASSERT_EQ(r.stages.size(), 1u);
  EXPECT_LT(r.stages[0].cost.back(), r.stages[0].cost.front());
}

TEST(SubmapAlignment, FullAlignmentRecoversThePoseWithinMillimetres) {
  const TwoSubmaps s;
  const Eigen::Matrix4d start = test::perturbed(s.T_true_b, 5.0, 0.2);
  const auto r = align_submaps(s.map(start), SubmapAlignmentConfig{});
  const PoseChange before = pose_change(s.T_true_b, start);
  const PoseChange e = error_of(r, s.T_true_b);
  EXPECT_LT(e.translation_m, 0.005) << "from " << before.translation_m << " m, " << e.rotation_deg << " deg";
  EXPECT_LT(e.rotation_deg, 0.3);
  ASSERT_EQ(r.stages.size(), 3u);
  EXPECT_EQ(r.stages[0].name, "latent l=1");
  EXPECT_EQ(r.stages[2].name, "sdf");
  for (const auto& st : r.stages) {
    EXPECT_EQ(int(st.cost.size()), st.iterations + 1);
    EXPECT_EQ(st.pairs, 2);  // both directions of the one overlap
    EXPECT_GT(st.points, 0);
  }
  // Submap 0 defines the world: it never moves.
  EXPECT_EQ((r.aligned[0] - r.initial[0]).norm(), 0.0);
}

TEST(SubmapAlignment, LatentCostGradientMatchesFiniteDifferences) {
  const TwoSubmaps s;
  const SdfMap map = s.map(test::perturbed(s.T_true_b, 2.0, 0.05), torch::kFloat64);
  SubmapAlignmentConfig c;
  c.max_points_per_pair = 400;
  for (const bool cosine : {false, true}) {
    c.feature_distance = cosine ? "cosine" : "l2";
    for (int level : {0, 1}) {
      SubmapAlignment a(map, c);
      a.begin_stage({true, level});
      const auto eps = torch::tensor({{0.01, -0.02, 0.015, 0.03, -0.01, 0.02}}, torch::kFloat64).requires_grad_(true);
      const auto g = torch::autograd::grad({a.cost(eps)}, {eps})[0];
      const double h = 1e-6;
      for (int k = 0; k < 6; ++k) {
        auto ep = eps.detach().clone(), em = eps.detach().clone();
        ep[0][k] += h;
        em[0][k] -= h;
        const double fd = (a.cost(ep).item<double>() - a.cost(em).item<double>()) / (2 * h);
        EXPECT_NEAR(g[0][k].item<double>(), fd, 1e-4 * std::max(1.0, std::abs(fd)))
            << (cosine ? "cosine" : "l2") << " level " << level << " coordinate " << k;
      }
    }
  }
}

TEST(SubmapAlignment, SubmapsWithoutOverlapKeepTheirPoses) {
  const TwoSubmaps s;
  SdfMap map = s.map(test::perturbed(s.T_true_b, 3.0, 0.1));
  Eigen::Matrix4d far = Eigen::Matrix4d::Identity();
  far(0, 3) = 100.0;
  const SdfSubmap c = test::analytic_submap(s.room->scene(), s.spec_a, far, map.submaps[0].field->decoder());
  map.submaps.push_back(c);
  const auto pairs = overlapping_pairs(map, {map.submaps[0].field->T_world_submap(),
                                             map.submaps[1].field->T_world_submap(), far});
  for (const auto& p : pairs) {
    EXPECT_NE(p.source, 2);
    EXPECT_NE(p.target, 2);
  }
  SubmapAlignmentConfig cfg;
  cfg.level_iterations = {10, 10};
  cfg.final_iterations = 5;
  const auto r = align_submaps(map, cfg);
  EXPECT_EQ((r.aligned[2] - far).norm(), 0.0);
  EXPECT_EQ((r.aligned[0] - r.initial[0]).norm(), 0.0);
  EXPECT_GT((r.aligned[1] - r.initial[1]).norm(), 0.0);
}

TEST(SubmapAlignment, OneSubmapIsLeftAsItIs) {
  const TwoSubmaps s;
  SdfMap map = s.map(s.T_true_b);
  map.submaps.resize(1);
  const auto r = align_submaps(map, SubmapAlignmentConfig{});
  EXPECT_TRUE(r.stages.empty());
  ASSERT_EQ(r.aligned.size(), 1u);
  EXPECT_EQ((r.aligned[0] - r.initial[0]).norm(), 0.0);
}

TEST(SubmapAlignment, SubmapsWithDifferentDecodersAreAnErrorNamingThem) {
  const TwoSubmaps s;
  SdfMap map = s.map(s.T_true_b);
  torch::manual_seed(3);
  const SdfDecoder other(SdfDecoderConfig{});
  map.submaps[1].field = SdfField(map.submaps[1].field->grid(), other, s.T_true_b);
  try {
    align_submaps(map, SubmapAlignmentConfig{});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("submaps 0 and 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("different SDF decoders"), std::string::npos) << e.what();
  }
}

TEST(SubmapAlignment, ConfigRejectsBadValuesNamingTheKey) {
  EXPECT_THROW(SubmapAlignmentConfig::from_json({{"levels", {2, 1}}, {"level_iterations", {1, 1}},
                                                 {"level_learning_rates", {0.1, 0.1}}},
                                                "align"),
               Error);
  try {
    SubmapAlignmentConfig::from_json({{"final_stage", "icp"}}, "align");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("align.final_stage"), std::string::npos) << e.what();
  }
  try {
    SubmapAlignmentConfig::from_json({{"final_lr_factor", 0.0}}, "align");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("align.final_lr_factor"), std::string::npos) << e.what();
  }
  const SubmapAlignmentConfig d;
  EXPECT_EQ(d.total_iterations(), 100);  // k_f1 + k_f2 + k_s of the paper's experiment
  const auto back = SubmapAlignmentConfig::from_json(d.to_json(), "align");
  EXPECT_EQ(back.to_json(), d.to_json());
}

TEST(SubmapAlignment, WithSubmapPosesSharesGridsAndDecoder) {
  const TwoSubmaps s;
  const SdfMap map = s.map(s.T_true_b);
  const Eigen::Matrix4d T = test::perturbed(s.T_true_b, 1.0, 0.1);
  const SdfMap out = with_submap_poses(map, {Eigen::Matrix4d::Identity(), T});
  EXPECT_EQ(out.submaps[1].field->grid().ptr(), map.submaps[1].field->grid().ptr());
  EXPECT_EQ((out.submaps[1].field->T_world_submap() - T).norm(), 0.0);
  EXPECT_EQ((map.submaps[1].field->T_world_submap() - s.T_true_b).norm(), 0.0);
}

}  // namespace
}  // namespace higs
