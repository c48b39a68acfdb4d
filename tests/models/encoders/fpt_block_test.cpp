// FPT block: the hashed neighbour search against a brute-force search, one
// LSA layer against a per-vertex reference of the formula, permutation
// equivariance, locality (masking), degenerate inputs, gradients, config.
#include "models/encoders/fpt_block.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "core/base/error.h"

namespace higs {
namespace {

// O(N^2 K) reference of hash_neighbours: same column order (dx outer, dz inner).
torch::Tensor brute_force_neighbours(const torch::Tensor& ijk, int radius) {
  const int64_t n = ijk.size(0), side = 2 * radius + 1;
  torch::Tensor out = torch::full({n, side * side * side}, -1, torch::kInt64);
  auto c = ijk.accessor<int64_t, 2>();
  auto o = out.accessor<int64_t, 2>();
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      const int64_t dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], dz = c[j][2] - c[i][2];
      if (std::abs(dx) > radius || std::abs(dy) > radius || std::abs(dz) > radius) continue;
      o[i][((dx + radius) * side + (dy + radius)) * side + (dz + radius)] = j;
    }
  }
  return out;
}

// n distinct lattice points drawn from a box of `extent`^3, shifted by -extent/2.
torch::Tensor fpt_random_vertices(int64_t n, int64_t extent) {
  const torch::Tensor lin = torch::randperm(extent * extent * extent, torch::kInt64).slice(0, 0, n);
  return torch::stack({torch::div(lin, extent * extent, "floor"),
                       torch::div(lin, extent, "floor").remainder(extent), lin.remainder(extent)},
                      1) -
         extent / 2;
}

// Rows of `nb` for the permuted vertex set: new row i is old row perm[i].
torch::Tensor fpt_relabel_neighbours(const torch::Tensor& nb, const torch::Tensor& perm) {
  const torch::Tensor inv = torch::empty_like(perm).index_put_({perm}, torch::arange(perm.size(0)));
  const torch::Tensor rows = nb.index_select(0, perm);
  return torch::where(rows.ge(0), inv.index({rows.clamp_min(0)}), rows);
}

double fpt_max_abs_diff(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

TEST(FptBlock, HashNeighboursMatchBruteForceSearch) {
  torch::manual_seed(0);
  for (int radius : {0, 1, 2}) {
    for (int64_t n : {0, 1, 2, 40, 300}) {
      const torch::Tensor ijk = fpt_random_vertices(n, 9);
      const torch::Tensor fast = hash_neighbours(ijk, radius);
      const int64_t side = 2 * radius + 1;
      ASSERT_EQ(fast.sizes(), (std::vector<int64_t>{n, side * side * side}));
      EXPECT_TRUE(torch::equal(fast, brute_force_neighbours(ijk, radius))) << "n " << n << " r " << radius;
      if (n > 0) {
        EXPECT_TRUE(torch::equal(fast.select(1, side * side * side / 2), torch::arange(n)));
      }
    }
  }
  // Far-apart coordinates (no packing collisions near the range limits).
  const torch::Tensor far = torch::tensor({{-1000000, 5, 7}, {1000000, 5, 7}, {999999, 6, 7}}, torch::kInt64);
  EXPECT_TRUE(torch::equal(hash_neighbours(far), brute_force_neighbours(far, 1)));
  EXPECT_THROW(hash_neighbours(torch::tensor({{1, 2, 3}, {1, 2, 3}}, torch::kInt64)), c10::Error);
  EXPECT_THROW(hash_neighbours(torch::tensor({{1 << 20, 0, 0}}, torch::kInt64)), c10::Error);
  EXPECT_THROW(hash_neighbours(torch::zeros({3, 3}, torch::kInt32)), c10::Error);
}

// A sheet-like vertex set (a thick plane) with neighbours and offsets.
struct FptTestScene {
  torch::Tensor ijk, neighbours, offset;
};

FptTestScene fpt_scene(int64_t n, torch::ScalarType dtype) {
  FptTestScene s;
  s.ijk = fpt_random_vertices(n, 7);
  s.ijk.select(1, 2).remainder_(2);  // z in {0, 1}: dense, many neighbours
  s.ijk = std::get<0>(torch::unique_dim(s.ijk, 0));
  s.ijk = s.ijk.index_select(0, torch::randperm(s.ijk.size(0), torch::kInt64));
  s.neighbours = hash_neighbours(s.ijk);
  s.offset = torch::rand({s.ijk.size(0), 3}, dtype) * 2 - 1;
  return s;
}

// Per-vertex reference of one LSA layer, straight from the formula in fpt_block.h.
torch::Tensor fpt_reference_lsa(LightweightSelfAttention& layer, const torch::Tensor& f,
                            const torch::Tensor& offset, const torch::Tensor& nb, int heads) {
  std::map<std::string, torch::Tensor> p;
  for (const auto& kv : layer->named_parameters()) p[kv.key()] = kv.value().detach();
  auto lin = [&](const std::string& m, const torch::Tensor& x) {
    return torch::matmul(x, p[m + ".weight"].t()) + p[m + ".bias"];
  };
  const torch::Tensor g = f + lin("pos_out", torch::relu(lin("pos_hidden", offset)));
  const torch::Tensor q = lin("query", g), v = lin("value", g);
  const int64_t n = f.size(0), c = f.size(1), hc = c / heads;
  torch::Tensor out = torch::zeros_like(f);
  for (int64_t i = 0; i < n; ++i) {
    for (int64_t k = 0; k < nb.size(1); ++k) {
      const int64_t j = nb[i][k].item<int64_t>();
      if (j < 0) continue;
      for (int64_t h = 0; h < heads; ++h) {
        const auto qh = q[i].slice(0, h * hc, (h + 1) * hc);
        const auto ph = p["rel_pos"][k].slice(0, h * hc, (h + 1) * hc);
        const auto a = torch::dot(qh, ph) / (qh.norm() * ph.norm());
        out[i].slice(0, h * hc, (h + 1) * hc) += a * v[j].slice(0, h * hc, (h + 1) * hc);
      }
    }
  }
  return lin("out", out);
}

TEST(FptBlock, AttentionLayerMatchesPerVertexReference) {
  torch::manual_seed(1);
  const FptTestScene s = fpt_scene(30, torch::kFloat64);
  LightweightSelfAttention layer(12, 3, 1);
  layer->to(torch::kFloat64);
  const torch::Tensor f = torch::randn({s.ijk.size(0), 12}, torch::kFloat64);
  const torch::Tensor fast = layer->forward(f, s.offset, s.neighbours);
  EXPECT_LT(fpt_max_abs_diff(fast, fpt_reference_lsa(layer, f, s.offset, s.neighbours, 3)), 1e-12);
}

TEST(FptBlock, TheRawNeighbourSumMatchesTheGatherLoop) {
  torch::manual_seed(5);
  const int64_t n = 200;
  const torch::Tensor ijk = torch::randint(0, 7, {n, 3}, torch::kInt64);
  const torch::Tensor unique_ijk = std::get<0>(torch::unique_dim(ijk, 0));
  const torch::Tensor nb = hash_neighbours(unique_ijk, 1);
  const int64_t m = unique_ijk.size(0);
  for (const auto dtype : {torch::kFloat32, torch::kFloat64}) {
    const torch::Tensor v = torch::randn({m, 4, 8}, dtype), a = torch::randn({m, 27, 4}, dtype);
    const torch::Tensor reference = neighbour_sum(v.clone().requires_grad_(true), a, nb).detach();
    torch::NoGradGuard no_grad;
    const torch::Tensor fast = neighbour_sum(v, a, nb);
    EXPECT_TRUE(torch::allclose(fast, reference, 1e-5, dtype == torch::kFloat32 ? 1e-5 : 1e-12));
  }
  EXPECT_THROW(neighbour_sum(torch::randn({m, 4, 8}), torch::randn({m, 26, 4}), nb), c10::Error);
}

TEST(FptBlock, IsPermutationEquivariantOverVertices) {
  torch::manual_seed(2);
  FptBlockConfig c;
  c.channels = 16;
  c.heads = 4;
  FptBlock block(c);
  block->to(torch::kFloat64);
  const FptTestScene s = fpt_scene(60, torch::kFloat64);
  const int64_t n = s.ijk.size(0);
  const torch::Tensor f = torch::randn({n, 16}, torch::kFloat64);
  const torch::Tensor perm = torch::randperm(n, torch::kInt64);
  const torch::Tensor nb_perm = fpt_relabel_neighbours(s.neighbours, perm);
  ASSERT_TRUE(torch::equal(nb_perm, hash_neighbours(s.ijk.index_select(0, perm))));
  for (bool train : {true, false}) {
    block->train(train);
    const torch::Tensor out = block->forward(f, s.offset, s.neighbours);
    const torch::Tensor out_perm =
        block->forward(f.index_select(0, perm), s.offset.index_select(0, perm), nb_perm);
    EXPECT_LT(fpt_max_abs_diff(out_perm, out.index_select(0, perm)), 1e-10) << "train " << train;
  }
}

TEST(FptBlock, OutputDependsOnTheNeighbourhoodOnly) {
  torch::manual_seed(3);
  // A row of vertices along x: vertex i's neighbours are i-1, i, i+1.
  const int64_t n = 9;
  const torch::Tensor zero = torch::zeros({n}, torch::kInt64);
  const torch::Tensor ijk = torch::stack({torch::arange(n, torch::kInt64), zero, zero}, 1);
  const torch::Tensor nb = hash_neighbours(ijk);
  const torch::Tensor offset = torch::rand({n, 3}) - 0.5;
  const torch::Tensor f = torch::randn({n, 8});
  torch::Tensor g = f.clone();
  g[6] += 5.0;  // two steps from vertex 4, three from vertex 3

  LightweightSelfAttention layer(8, 2, 1);
  const torch::Tensor d1 = (layer->forward(g, offset, nb) - layer->forward(f, offset, nb)).abs().sum(1);
  EXPECT_EQ(d1[4].item<float>(), 0.0f);  // outside the 3x3x3 neighbourhood
  EXPECT_GT(d1[5].item<float>(), 0.0f);

  FptBlockConfig c;
  c.channels = 8;
  c.heads = 2;
  FptBlock block(c);
  block->eval();  // batch statistics would couple every vertex
  const torch::Tensor d2 = (block->forward(g, offset, nb) - block->forward(f, offset, nb)).abs().sum(1);
  EXPECT_EQ(d2[3].item<float>(), 0.0f);  // two stacked layers reach two steps
  EXPECT_GT(d2[4].item<float>(), 0.0f);
}

TEST(FptBlock, HandlesIsolatedVerticesAndEmptyInput) {
  torch::manual_seed(4);
  FptBlockConfig c;
  c.channels = 8;
  c.heads = 2;
  FptBlock block(c);
  const torch::Tensor ijk = torch::tensor({{0, 0, 0}, {5, 0, 0}, {0, 9, 0}, {3, 3, 3}}, torch::kInt64);
  const torch::Tensor nb = hash_neighbours(ijk);
  EXPECT_EQ(nb.ge(0).sum().item<int64_t>(), 4);  // each vertex sees itself only
  const torch::Tensor out = block->forward(torch::randn({4, 8}), torch::zeros({4, 3}), nb);
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{4, 8}));
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());

  const torch::Tensor none = hash_neighbours(torch::zeros({0, 3}, torch::kInt64));
  EXPECT_EQ(none.sizes(), (std::vector<int64_t>{0, 27}));
  EXPECT_EQ(block->forward(torch::zeros({0, 8}), torch::zeros({0, 3}), none).sizes(),
            (std::vector<int64_t>{0, 8}));
  block->eval();
  const torch::Tensor one =
      block->forward(torch::randn({1, 8}), torch::zeros({1, 3}), hash_neighbours(ijk.slice(0, 0, 1)));
  EXPECT_TRUE(torch::isfinite(one).all().item<bool>());

  EXPECT_THROW(block->forward(torch::randn({4, 7}), torch::zeros({4, 3}), nb), c10::Error);
  EXPECT_THROW(block->forward(torch::randn({4, 8}), torch::zeros({3, 3}), nb), c10::Error);
  EXPECT_THROW(block->forward(torch::randn({4, 8}, torch::kFloat64), torch::zeros({4, 3}), nb), c10::Error);
}

TEST(FptBlock, GradientsReachEveryParameterInBothPrecisions) {
  for (auto dtype : {torch::kFloat32, torch::kFloat64}) {
    torch::manual_seed(5);
    FptBlockConfig c;
    c.channels = 8;
    c.heads = 2;
    FptBlock block(c);
    block->to(dtype);
    const FptTestScene s = fpt_scene(40, dtype);
    const torch::Tensor f = torch::randn({s.ijk.size(0), 8}, dtype);
    const torch::Tensor out = block->forward(f, s.offset, s.neighbours);
    EXPECT_EQ(out.scalar_type(), dtype);
    (out * torch::randn_like(out)).sum().backward();
    for (const auto& p : block->named_parameters()) {
      ASSERT_TRUE(p.value().grad().defined()) << p.key();
      EXPECT_TRUE(torch::isfinite(p.value().grad()).all().item<bool>()) << p.key();
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    }
  }
}

TEST(FptBlock, ConfigChecksKeysAndValues) {
  auto message = [](const Json& j) {
    try {
      FptBlockConfig::from_json(j, "fpt");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{"heads", 7}}).find("fpt.heads"), std::string::npos);
  EXPECT_NE(message({{"channels", 0}}).find("fpt.channels"), std::string::npos);
  EXPECT_NE(message({{"radius", -1}}).find("fpt.radius"), std::string::npos);
  EXPECT_NE(message({{"head", 4}}).find("fpt.head"), std::string::npos);
  const FptBlockConfig c = FptBlockConfig::from_json({{"channels", 32}, {"heads", 4}, {"radius", 2}}, "fpt");
  EXPECT_EQ(FptBlockConfig::from_json(c.to_json(), "fpt").to_json(), c.to_json());
  EXPECT_EQ(c.radius, 2);
}

}  // namespace
}  // namespace higs
