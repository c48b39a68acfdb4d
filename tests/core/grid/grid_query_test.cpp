// Fused grid query vs the tensor-op reference, and finite-difference checks
// of its gradients (features and points) in double precision.
#include "core/grid/grid_query.h"

#include <gtest/gtest.h>

#include "core/grid/grid_query_reference.h"

namespace higs {
namespace {

// Extents that are no multiple of the voxel sizes, so the last cells reach past bounds_max.
GridSpec small_spec(bool sparse0, bool sparse1) {
  GridSpec s;
  s.bounds_min = {-1.0, -0.5, 0.0};
  s.bounds_max = {1.0, 0.7, 0.9};
  s.levels = {{0.5, 3, sparse0}, {0.2, 5, sparse1}};
  return s;
}

struct Level {
  torch::Tensor features, index;
};

// Features N(0,1); sparse levels get a shuffled index with ~30% missing vertices.
std::vector<Level> make_levels(const GridSpec& spec, torch::Dtype dtype) {
  std::vector<Level> out;
  for (int l = 0; l < spec.num_levels(); ++l) {
    const auto r = spec.resolution(l);
    const int64_t nv = spec.num_vertices(l);
    Level lv;
    if (spec.levels[l].sparse) {
      const torch::Tensor keep = torch::rand({nv}) > 0.3;
      const int64_t rows = keep.sum().item<int64_t>();
      torch::Tensor q = torch::full({nv}, -1, torch::kInt32);
      q.index_put_({keep}, torch::randperm(rows, torch::kInt32));
      lv.index = q.reshape({r[0], r[1], r[2]});
      lv.features = torch::randn({rows, spec.levels[l].feature_dim}, torch::dtype(dtype));
    } else {
      lv.features = torch::randn({nv, spec.levels[l].feature_dim}, torch::dtype(dtype));
    }
    out.push_back(lv);
  }
  return out;
}

std::vector<torch::Tensor> feats_of(const std::vector<Level>& lv) {
  std::vector<torch::Tensor> f;
  for (const auto& l : lv) f.push_back(l.features);
  return f;
}
std::vector<torch::Tensor> index_of(const std::vector<Level>& lv) {
  std::vector<torch::Tensor> q;
  for (const auto& l : lv) q.push_back(l.index);
  return q;
}

// Random interior points, points on vertices, cell faces and the bounds, and outside points.
torch::Tensor test_points(const GridSpec& spec, torch::Dtype dtype, int64_t n_random) {
  const auto lo = torch::tensor({spec.bounds_min.x(), spec.bounds_min.y(), spec.bounds_min.z()},
                                torch::kFloat64);
  const auto hi = torch::tensor({spec.bounds_max.x(), spec.bounds_max.y(), spec.bounds_max.z()},
                                torch::kFloat64);
  std::vector<torch::Tensor> parts;
  parts.push_back(lo + torch::rand({n_random, 3}, torch::kFloat64) * (hi - lo));
  parts.push_back(torch::stack({lo, hi}));
  // Vertices of the fine level and points on its cell faces.
  const double v = spec.levels[1].voxel_size_m;
  parts.push_back(lo + v * torch::tensor({{1.0, 2.0, 3.0}, {0.0, 1.0, 2.0}, {4.0, 0.0, 0.0}},
                                         torch::kFloat64));
  parts.push_back(lo + torch::tensor({{2 * v, 0.33, 0.41}, {0.71, 3 * v, 0.12}}, torch::kFloat64));
  // Corners mixing min and max faces, then outside on each side.
  parts.push_back(torch::stack({torch::stack({hi[0], lo[1], hi[2]}),
                                torch::stack({lo[0], hi[1], lo[2]})}));
  parts.push_back(torch::tensor({{-1.2, 0.0, 0.5}, {0.0, 0.8, 0.5}, {0.0, 0.0, -0.01},
                                 {1.3, 0.9, 1.0}, {0.2, -0.6, 0.3}},
                                torch::kFloat64));
  return torch::cat(parts, 0).to(dtype);
}

struct Result {
  torch::Tensor out, grad_points;
  std::vector<torch::Tensor> grad_features;
};

template <class Fn>
Result run(Fn&& fn, const GridSpec& spec, const torch::Tensor& points,
           const std::vector<Level>& levels, const torch::Tensor& weights,
           const std::vector<bool>& enabled = {}) {
  torch::Tensor p = points.clone().requires_grad_(true);
  std::vector<torch::Tensor> f;
  for (const auto& l : levels) f.push_back(l.features.clone().requires_grad_(true));
  Result r;
  r.out = fn(p, spec, f, index_of(levels), enabled);
  (r.out * weights).sum().backward();
  r.grad_points = p.grad();
  for (auto& t : f) r.grad_features.push_back(t.grad());
  return r;
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

class GridQueryVsReference : public ::testing::TestWithParam<std::pair<bool, bool>> {};

TEST_P(GridQueryVsReference, ForwardAndGradientsMatchInFloat) {
  torch::manual_seed(7);
  const GridSpec spec = small_spec(GetParam().first, GetParam().second);
  const auto levels = make_levels(spec, torch::kFloat32);
  const torch::Tensor pts = test_points(spec, torch::kFloat32, 300);
  const torch::Tensor w = torch::randn({pts.size(0), spec.total_feature_dim()});
  const Result fused = run(grid_query, spec, pts, levels, w);
  const Result ref = run(grid_query_reference, spec, pts, levels, w);
  ASSERT_EQ(fused.out.sizes(), (std::vector<int64_t>{pts.size(0), 8}));
  EXPECT_LT(max_diff(fused.out, ref.out), 1e-5);
  EXPECT_LT(max_diff(fused.grad_points, ref.grad_points), 1e-5);
  for (size_t l = 0; l < levels.size(); ++l) {
    EXPECT_LT(max_diff(fused.grad_features[l], ref.grad_features[l]), 1e-5) << "level " << l;
  }
  // The last 5 points lie outside the bounds: zero features, zero point gradient.
  EXPECT_EQ(fused.out.slice(0, -5).abs().max().item<float>(), 0.0f);
  EXPECT_EQ(fused.grad_points.slice(0, -5).abs().max().item<float>(), 0.0f);
  // Interior points see nonzero features (the fixture has data in every cell of dense levels).
  EXPECT_GT(fused.out.slice(0, 0, 300).abs().sum().item<float>(), 0.0f);
}

INSTANTIATE_TEST_SUITE_P(DenseSparseMixed, GridQueryVsReference,
                         ::testing::Values(std::make_pair(false, false), std::make_pair(true, true),
                                           std::make_pair(false, true)));

// Central finite differences of L = sum(f(x) * W) w.r.t. every point
// coordinate and every feature entry, against the analytic gradient.
void gradcheck(const GridSpec& spec) {
  torch::manual_seed(11);
  const auto levels = make_levels(spec, torch::kFloat64);
  // Random interior points only: finite differences are invalid across cell faces.
  const torch::Tensor pts = test_points(spec, torch::kFloat64, 12).slice(0, 0, 12);
  const torch::Tensor w = torch::randn({pts.size(0), spec.total_feature_dim()}, torch::kFloat64);
  const Result an = run(grid_query, spec, pts, levels, w);
  const double eps = 1e-6;
  auto loss = [&](const torch::Tensor& p, const std::vector<torch::Tensor>& f) {
    torch::NoGradGuard g;
    return (grid_query(p, spec, f, index_of(levels)) * w).sum().item<double>();
  };
  const auto f0 = feats_of(levels);
  auto* pp = pts.data_ptr<double>();
  for (int64_t i = 0; i < pts.numel(); ++i) {
    const double keep = pp[i];
    pp[i] = keep + eps;
    const double up = loss(pts, f0);
    pp[i] = keep - eps;
    const double down = loss(pts, f0);
    pp[i] = keep;
    EXPECT_NEAR(an.grad_points.view(-1)[i].item<double>(), (up - down) / (2 * eps), 1e-6)
        << "point coordinate " << i;
  }
  for (size_t l = 0; l < levels.size(); ++l) {
    torch::Tensor f = levels[l].features;
    auto* fp = f.data_ptr<double>();
    for (int64_t i = 0; i < f.numel(); ++i) {
      const double keep = fp[i];
      fp[i] = keep + eps;
      const double up = loss(pts, f0);
      fp[i] = keep - eps;
      const double down = loss(pts, f0);
      fp[i] = keep;
      EXPECT_NEAR(an.grad_features[l].view(-1)[i].item<double>(), (up - down) / (2 * eps), 1e-6)
          << "level " << l << " feature entry " << i;
    }
  }
}

TEST(GridQuery, GradcheckDenseDouble) { gradcheck(small_spec(false, false)); }
TEST(GridQuery, GradcheckSparseDouble) { gradcheck(small_spec(true, true)); }

TEST(GridQuery, DisabledLevelGivesZerosAndNoGradient) {
  torch::manual_seed(3);
  const GridSpec spec = small_spec(false, true);
  const auto levels = make_levels(spec, torch::kFloat32);
  const torch::Tensor pts = test_points(spec, torch::kFloat32, 50);
  const torch::Tensor w = torch::randn({pts.size(0), 8});
  const Result fused = run(grid_query, spec, pts, levels, w, {true, false});
  const Result ref = run(grid_query_reference, spec, pts, levels, w, {true, false});
  EXPECT_EQ(fused.out.slice(1, 3).abs().max().item<float>(), 0.0f);
  EXPECT_LT(max_diff(fused.out, ref.out), 1e-5);
  EXPECT_LT(max_diff(fused.grad_points, ref.grad_points), 1e-5);
  EXPECT_FALSE(fused.grad_features[1].defined());
  EXPECT_LT(max_diff(fused.grad_features[0], ref.grad_features[0]), 1e-5);
}

TEST(GridQuery, FeatureGradientIdenticalForAnyThreadCount) {
  torch::manual_seed(5);
  const GridSpec spec = small_spec(false, true);
  const auto levels = make_levels(spec, torch::kFloat32);
  const torch::Tensor pts = test_points(spec, torch::kFloat32, 5000);
  const torch::Tensor w = torch::randn({pts.size(0), 8});
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);
  const Result one = run(grid_query, spec, pts, levels, w);
  torch::set_num_threads(std::max(2, threads));
  const Result many = run(grid_query, spec, pts, levels, w);
  torch::set_num_threads(threads);
  for (size_t l = 0; l < levels.size(); ++l) {
    EXPECT_TRUE(torch::equal(one.grad_features[l], many.grad_features[l])) << "level " << l;
  }
  EXPECT_TRUE(torch::equal(one.out, many.out));
}

// Points without gradient (mapping): the backward scatters from the
// forward's corner records instead of locating every point again. Same rows,
// weights and order, so the feature gradients must be bit-identical to the
// full backward's (which the gradchecks above cover), with levels disabled
// too, and close to the reference's.
TEST(GridQuery, FeatureGradientFromForwardRecordsIsIdentical) {
  torch::manual_seed(13);
  for (const auto& sparse : {std::make_pair(false, false), std::make_pair(true, true), std::make_pair(false, true)}) {
    const GridSpec spec = small_spec(sparse.first, sparse.second);
    const auto levels = make_levels(spec, torch::kFloat32);
    const torch::Tensor pts = test_points(spec, torch::kFloat32, 2000);
    const torch::Tensor w = torch::randn({pts.size(0), 8});
    for (const std::vector<bool>& enabled : {std::vector<bool>{}, std::vector<bool>{true, false}}) {
      const Result full = run(grid_query, spec, pts, levels, w, enabled);
      std::vector<torch::Tensor> f;
      for (const auto& l : levels) f.push_back(l.features.clone().requires_grad_(true));
      const torch::Tensor out = grid_query(pts, spec, f, index_of(levels), enabled);
      (out * w).sum().backward();
      EXPECT_TRUE(torch::equal(out, full.out));
      for (size_t l = 0; l < levels.size(); ++l) {
        ASSERT_EQ(f[l].grad().defined(), full.grad_features[l].defined()) << "level " << l;
        if (!f[l].grad().defined()) continue;
        EXPECT_TRUE(torch::equal(f[l].grad(), full.grad_features[l])) << "level " << l;
      }
      const Result ref = run(grid_query_reference, spec, pts, levels, w, enabled);
      EXPECT_LT(max_diff(f[0].grad(), ref.grad_features[0]), 1e-4);
    }
  }
}

TEST(GridQuery, DoublePointsWithFloatFeatures) {
  torch::manual_seed(9);
  const GridSpec spec = small_spec(false, false);
  const auto levels = make_levels(spec, torch::kFloat32);
  torch::Tensor p = test_points(spec, torch::kFloat64, 20).requires_grad_(true);
  const torch::Tensor out = grid_query(p, spec, feats_of(levels), index_of(levels));
  EXPECT_EQ(out.scalar_type(), torch::kFloat32);
  out.sum().backward();
  ASSERT_TRUE(p.grad().defined());
  EXPECT_EQ(p.grad().scalar_type(), torch::kFloat64);
}

TEST(GridQuery, EmptyBatchAndNoGradMode) {
  const GridSpec spec = small_spec(true, false);
  const auto levels = make_levels(spec, torch::kFloat32);
  const torch::Tensor out =
      grid_query(torch::zeros({0, 3}), spec, feats_of(levels), index_of(levels));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{0, 8}));
  torch::NoGradGuard g;
  const torch::Tensor pts = test_points(spec, torch::kFloat32, 10);
  const torch::Tensor a = grid_query(pts, spec, feats_of(levels), index_of(levels));
  const torch::Tensor b = grid_query_reference(pts, spec, feats_of(levels), index_of(levels));
  EXPECT_LT(max_diff(a, b), 1e-5);
}

TEST(GridQuery, RejectsBadInputs) {
  const GridSpec spec = small_spec(false, true);
  const auto levels = make_levels(spec, torch::kFloat32);
  const auto f = feats_of(levels);
  const auto q = index_of(levels);
  EXPECT_THROW(grid_query(torch::zeros({4, 2}), spec, f, q), c10::Error);
  EXPECT_THROW(grid_query(torch::zeros({4, 3}), spec, {f[0]}, {q[0]}), c10::Error);
  EXPECT_THROW(grid_query(torch::zeros({4, 3}), spec, {f[0].slice(0, 1), f[1]}, q), c10::Error);
  EXPECT_THROW(grid_query(torch::zeros({4, 3}), spec, f, {q[0], q[1].to(torch::kInt64)}),
               c10::Error);
  EXPECT_THROW(grid_query(torch::zeros({4, 3}), spec, {f[0], f[1].to(torch::kFloat64)}, q),
               c10::Error);
}

}  // namespace
}  // namespace higs
