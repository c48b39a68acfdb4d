// GridSpec layout and config, HierarchicalGrid allocation, growth, level
// switches, memory report and level tensor access.
#include "core/grid/hierarchical_grid.h"

#include <gtest/gtest.h>

#include "core/grid/grid_allocation.h"
#include "core/grid/grid_query.h"
#include "core/grid/grid_query_reference.h"

namespace higs {
namespace {

GridSpec vl_spec() {
  GridSpec s;
  s.bounds_min = {0.0, 0.0, 0.0};
  s.bounds_max = {2.0, 1.5, 1.0};
  s.levels = {{0.5, 4, false}, {0.25, 3, true}, {0.1, 6, true}};
  return s;
}

TEST(GridSpec, ResolutionCoversBounds) {
  GridSpec s;
  s.bounds_min = {0, 0, 0};
  s.bounds_max = {10.0, 1.0, 0.95};
  s.levels = {{0.1, 4, false}, {0.3, 2, true}};
  EXPECT_EQ(s.resolution(0), (std::array<int64_t, 3>{101, 11, 11}));  // 0.95 / 0.1 -> 10 cells
  EXPECT_EQ(s.resolution(1), (std::array<int64_t, 3>{35, 5, 5}));     // ceil(33.3) + 1
  EXPECT_EQ(s.num_vertices(0), 101 * 11 * 11);
  EXPECT_EQ(s.total_feature_dim(), 6);
  EXPECT_EQ(s.feature_offset(1), 4);
  EXPECT_TRUE(s.vertex_position(1, 34, 0, 0).x() >= s.bounds_max.x());
}

TEST(GridSpec, JsonRoundTripAndErrors) {
  const GridSpec s = vl_spec();
  const GridSpec back = GridSpec::from_json(s.to_json(), "grid");
  EXPECT_TRUE(back == s);
  Json bad = s.to_json();
  bad["levels"][1]["voxel_size"] = 0.1;
  try {
    GridSpec::from_json(bad, "grid");
    FAIL() << "unknown key accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("grid.levels[1].voxel_size"), std::string::npos)
        << e.what();
  }
  bad = s.to_json();
  bad["levels"][0]["voxel_size_m"] = -0.5;
  EXPECT_THROW(GridSpec::from_json(bad, "grid"), Error);
  bad = s.to_json();
  bad["bounds_max"] = {2.0, -1.0, 1.0};
  EXPECT_THROW(GridSpec::from_json(bad, "grid"), Error);
  EXPECT_THROW(GridSpec::from_json(Json{{"levels", Json::array()}}, "grid"), Error);
  const GridSpec def = GridSpec::from_json(Json::object(), "grid");
  EXPECT_EQ(def.levels.size(), 2u);
  EXPECT_DOUBLE_EQ(def.levels[1].voxel_size_m, 0.1);
  EXPECT_TRUE(GridSpec::default_vl(def.bounds_min, def.bounds_max).levels[0].sparse);
  EXPECT_EQ(GridSpec::default_vl(def.bounds_min, def.bounds_max).total_feature_dim(), 128);
}

TEST(HierarchicalGrid, ConstructionShapes) {
  torch::manual_seed(1);
  HierarchicalGrid grid(vl_spec());
  const auto r0 = grid->spec().resolution(0);
  EXPECT_EQ(grid->level_features(0).sizes(), (std::vector<int64_t>{r0[0] * r0[1] * r0[2], 4}));
  EXPECT_FALSE(grid->level_index(0).defined());
  EXPECT_EQ(grid->num_feature_rows(2), 0);
  EXPECT_EQ(grid->level_index(2).min().item<int>(), -1);
  EXPECT_EQ(grid->parameters().size(), 3u);
  EXPECT_EQ(grid->buffers().size(), 2u);
  EXPECT_GT(grid->level_features(0).abs().sum().item<float>(), 0.0f);  // normal init
  const torch::Tensor out = grid->query(torch::rand({10, 3}));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{10, 13}));
  EXPECT_EQ(out.slice(1, 4).abs().max().item<float>(), 0.0f);  // nothing allocated yet
}

// Brute force: a vertex is marked when one of its cells is within reach of a point.
TEST(HierarchicalGrid, AllocationMatchesBruteForce) {
  const GridSpec spec = vl_spec();
  const torch::Tensor pts = torch::tensor({{0.52, 0.61, 0.33}, {1.97, 0.05, 0.9}, {3.0, 3.0, 3.0}},
                                          torch::kFloat64);
  const double dist = 0.15;
  const torch::Tensor marks = mark_vertices_near(spec, 2, pts, dist);
  const auto r = spec.resolution(2);
  const double v = spec.levels[2].voxel_size_m;
  auto a = marks.accessor<bool, 3>();
  int64_t mismatches = 0, marked = 0;
  for (int64_t x = 0; x < r[0]; ++x)
    for (int64_t y = 0; y < r[1]; ++y)
      for (int64_t z = 0; z < r[2]; ++z) {
        bool expect = false;
        for (int64_t cx = std::max<int64_t>(x - 1, 0); cx <= std::min(x, r[0] - 2); ++cx)
          for (int64_t cy = std::max<int64_t>(y - 1, 0); cy <= std::min(y, r[1] - 2); ++cy)
            for (int64_t cz = std::max<int64_t>(z - 1, 0); cz <= std::min(z, r[2] - 2); ++cz)
              for (int64_t i = 0; i < pts.size(0); ++i) {
                double d2 = 0;
                const int64_t c[3] = {cx, cy, cz};
                for (int k = 0; k < 3; ++k) {
                  const double p = pts[i][k].item<double>(), lo = c[k] * v, hi = lo + v;
                  const double g = p < lo ? lo - p : (p > hi ? p - hi : 0.0);
                  d2 += g * g;
                }
                expect = expect || d2 <= dist * dist;
              }
        mismatches += expect != a[x][y][z];
        marked += expect;
      }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(marked, 8);
}

TEST(HierarchicalGrid, StoredVertexIdsGatherADensePredictionIntoTheRows) {
  const GridSpec spec = vl_spec();
  HierarchicalGrid grid(spec);
  grid->allocate_near(2, torch::tensor({{0.52, 0.61, 0.33}, {1.97, 0.05, 0.9}}, torch::kFloat64), 0.15);
  const auto index = grid->level_index(2);
  const auto ids = stored_vertex_ids(index);
  ASSERT_EQ(ids.size(0), grid->num_feature_rows(2));
  // Row j of the level sits at vertex ids[j]: Q_l there is j.
  EXPECT_TRUE(index.flatten().index_select(0, ids).to(torch::kInt64).equal(torch::arange(ids.size(0))));
  // Gathering a dense prediction keeps the values the dense level would hold.
  const auto dense = torch::randn({spec.num_vertices(2), spec.levels[2].feature_dim});
  grid->set_level(2, dense.index_select(0, ids), index);
  const auto p = torch::tensor({{0.52f, 0.61f, 0.33f}});
  GridSpec dense_spec = spec;
  for (auto& l : dense_spec.levels) l.sparse = false;
  const int64_t c0 = spec.levels[0].feature_dim + spec.levels[1].feature_dim;
  std::vector<torch::Tensor> f, no_index(3);
  for (int l = 0; l < 3; ++l) f.push_back(l == 2 ? dense : torch::zeros({spec.num_vertices(l), spec.levels[l].feature_dim}));
  const auto want = grid_query(p, dense_spec, f, no_index).slice(1, c0);
  grid->set_level_enabled(0, false);
  grid->set_level_enabled(1, false);
  EXPECT_TRUE(torch::allclose(grid->query(p).slice(1, c0), want, 1e-5, 1e-6));
  // A sparse level whose rows are not 0..N-1 is refused.
  EXPECT_THROW(stored_vertex_ids(torch::full({2, 2, 2}, 3, torch::kInt32)), c10::Error);
}

TEST(HierarchicalGrid, GrowthKeepsFeaturesAndIndex) {
  torch::manual_seed(2);
  GridInitConfig init;
  init.grow_type = "zeros";
  HierarchicalGrid grid(vl_spec(), init);
  const torch::Tensor first = torch::tensor({{0.5, 0.5, 0.5}});
  const int64_t added = grid->allocate_near(first, 0.05);
  EXPECT_GT(added, 0);
  EXPECT_EQ(grid->num_feature_rows(1) + grid->num_feature_rows(2), added);
  {
    torch::NoGradGuard g;
    grid->level_features(2).normal_();
  }
  const torch::Tensor f_before = grid->level_features(2).clone();
  const torch::Tensor q_before = grid->level_index(2).clone();
  const torch::Tensor out_before = grid->query(first).detach();
  const torch::Tensor second = torch::tensor({{0.5, 0.5, 0.5}, {1.5, 1.0, 0.2}});
  EXPECT_GT(grid->allocate_near(second, 0.2), 0);
  const torch::Tensor q_after = grid->level_index(2);
  const torch::Tensor was = q_before >= 0;
  EXPECT_TRUE(torch::equal(q_after.masked_select(was), q_before.masked_select(was)));
  const int64_t old_rows = f_before.size(0);
  EXPECT_TRUE(torch::equal(grid->level_features(2).slice(0, 0, old_rows), f_before));
  EXPECT_EQ(grid->level_features(2).slice(0, old_rows).abs().max().item<float>(), 0.0f);
  // Rows are unique and dense in [0, N_l).
  const torch::Tensor rows = std::get<0>(torch::sort(q_after.masked_select(q_after >= 0)));
  EXPECT_TRUE(torch::equal(rows, torch::arange(grid->num_feature_rows(2), torch::kInt32)));
  EXPECT_TRUE(torch::allclose(grid->query(first), out_before));
  EXPECT_EQ(grid->allocate_near(second, 0.2), 0);  // nothing new the second time
  EXPECT_THROW(grid->allocate_near(0, second, 0.2), c10::Error);  // dense level
}

TEST(HierarchicalGrid, QueryAtSurfaceMatchesReference) {
  torch::manual_seed(4);
  HierarchicalGrid grid(vl_spec());
  const torch::Tensor surface = torch::rand({200, 3}) * torch::tensor({2.0f, 1.5f, 0.0f}) +
                                torch::tensor({0.0f, 0.0f, 0.4f});
  grid->allocate_near(surface, 0.1);
  const torch::Tensor pts = surface + 0.05 * torch::randn({200, 3});
  const torch::Tensor a = grid->query(pts);
  const torch::Tensor b =
      grid_query_reference(pts, grid->spec(), grid->features(), grid->indices());
  EXPECT_LT((a - b).abs().max().item<float>(), 1e-5f);
  EXPECT_GT(a.slice(1, 7).abs().sum().item<float>(), 0.0f);
}

TEST(HierarchicalGrid, EnableAndFreeze) {
  torch::manual_seed(6);
  HierarchicalGrid grid(vl_spec());
  grid->allocate_near(torch::tensor({{1.0, 0.7, 0.5}}), 0.3);
  const torch::Tensor pts = torch::tensor({{1.01, 0.72, 0.49}, {0.9, 0.65, 0.55}});
  grid->set_level_enabled(0, false);
  EXPECT_FALSE(grid->level_enabled(0));
  EXPECT_EQ(grid->query(pts).slice(1, 0, 4).abs().max().item<float>(), 0.0f);
  grid->set_level_enabled(0, true);
  EXPECT_GT(grid->query(pts).slice(1, 0, 4).abs().max().item<float>(), 0.0f);

  grid->set_level_frozen(1, true);
  EXPECT_TRUE(grid->level_frozen(1));
  grid->query(pts).sum().backward();
  EXPECT_TRUE(grid->level_features(0).grad().defined());
  EXPECT_FALSE(grid->level_features(1).grad().defined());
  EXPECT_TRUE(grid->level_features(2).grad().defined());
  grid->set_level_frozen(1, false);
  EXPECT_TRUE(grid->level_features(1).requires_grad());
}

TEST(HierarchicalGrid, MemoryReport) {
  HierarchicalGrid grid(vl_spec());
  grid->allocate_near(torch::tensor({{1.0, 0.7, 0.5}}), 0.3);
  const auto m = grid->memory_bytes();
  ASSERT_EQ(m.size(), 3u);
  const GridSpec& s = grid->spec();
  EXPECT_EQ(m[0].feature_bytes, s.num_vertices(0) * 4 * 4);
  EXPECT_EQ(m[0].index_bytes, 0);
  EXPECT_EQ(m[2].feature_rows, grid->num_feature_rows(2));
  EXPECT_EQ(m[2].feature_bytes, grid->num_feature_rows(2) * 6 * 4);
  EXPECT_EQ(m[2].index_bytes, s.num_vertices(2) * 4);
  EXPECT_EQ(grid->total_memory_bytes(),
            m[0].total_bytes() + m[1].total_bytes() + m[2].total_bytes());
}

TEST(HierarchicalGrid, SetLevelValidatesAndRoundTrips) {
  torch::manual_seed(8);
  HierarchicalGrid a(vl_spec());
  a->allocate_near(torch::tensor({{1.0, 0.7, 0.5}, {0.2, 0.2, 0.2}}), 0.25);
  HierarchicalGrid b(vl_spec());
  for (int l = 0; l < a->num_levels(); ++l) {
    b->set_level(l, a->level_features(l).detach().clone(),
                 a->level_index(l).defined() ? a->level_index(l).clone() : torch::Tensor());
  }
  const torch::Tensor pts = torch::rand({100, 3}) * torch::tensor({2.0f, 1.5f, 1.0f});
  EXPECT_TRUE(torch::equal(a->query(pts), b->query(pts)));
  EXPECT_THROW(b->set_level(0, torch::zeros({5, 4})), c10::Error);
  const torch::Tensor q = a->level_index(2).clone();
  EXPECT_THROW(b->set_level(2, torch::zeros({1, 6}), q), c10::Error);  // rows out of range
  EXPECT_THROW(b->set_level(2, a->level_features(2).detach(), q.to(torch::kInt64)), c10::Error);
  EXPECT_THROW(b->set_level(2, torch::zeros({3, 5}), q), c10::Error);  // wrong feature dim
}

TEST(HierarchicalGrid, DtypeCastKeepsInt32Index) {
  HierarchicalGrid grid(vl_spec());
  grid->to(torch::kFloat64);
  EXPECT_EQ(grid->level_features(0).scalar_type(), torch::kFloat64);
  EXPECT_EQ(grid->level_index(1).scalar_type(), torch::kInt32);
  grid->allocate_near(torch::tensor({{1.0, 0.7, 0.5}}), 0.2);
  EXPECT_EQ(grid->level_features(2).scalar_type(), torch::kFloat64);
  EXPECT_EQ(grid->query(torch::rand({3, 3}, torch::kFloat64)).scalar_type(), torch::kFloat64);
}

TEST(GridInitConfig, JsonAndZerosInit) {
  const GridInitConfig c = GridInitConfig::from_json(Json{{"type", "zeros"}}, "grid.init");
  EXPECT_EQ(c.type, "zeros");
  EXPECT_THROW(GridInitConfig::from_json(Json{{"type", "uniform"}}, "grid.init"), Error);
  EXPECT_THROW(GridInitConfig::from_json(Json{{"std", -1.0}}, "grid.init"), Error);
  HierarchicalGrid grid(vl_spec(), c);
  EXPECT_EQ(grid->level_features(0).abs().max().item<float>(), 0.0f);
  EXPECT_EQ(GridInitConfig::from_json(c.to_json(), "").type, "zeros");
}

}  // namespace
}  // namespace higs
