#include "core/mesh/marching_cubes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "core/mesh/marching_cubes_table.h"

namespace higs {
namespace {

constexpr double kRadius = 0.7;
constexpr double kVoxel = 0.05;

SdfBatch sphere_sdf(const torch::Tensor& points) {
  return {points.norm(2, 1) - static_cast<float>(kRadius), torch::Tensor()};
}

// Bounds offset from the sphere's centre so that no lattice point lies
// exactly on the surface.
const Eigen::Vector3d kMin(-0.9877, -0.9931, -1.0042);
const Eigen::Vector3d kMax(1.0, 1.0, 1.0);

MarchingCubesConfig sphere_config() {
  MarchingCubesConfig c;
  c.voxel_size_m = kVoxel;
  return c;
}

struct EdgeStats {
  int64_t boundary = 0;      // undirected edges used by one face
  int64_t non_manifold = 0;  // used by more than two faces
  int64_t misoriented = 0;   // directed edge used twice (neighbours disagree)
  int64_t edges = 0;
};

EdgeStats edge_stats(const TriangleMesh& m) {
  std::map<std::pair<int64_t, int64_t>, int> directed;
  const auto f = m.faces.accessor<int64_t, 2>();
  for (int64_t i = 0; i < m.num_faces(); ++i) {
    for (int k = 0; k < 3; ++k) ++directed[{f[i][k], f[i][(k + 1) % 3]}];
  }
  EdgeStats s;
  std::set<std::pair<int64_t, int64_t>> seen;
  for (const auto& [e, count] : directed) {
    if (count > 1) ++s.misoriented;
    const auto key = std::minmax(e.first, e.second);
    if (!seen.insert(key).second) continue;
    ++s.edges;
    auto it = directed.find({e.second, e.first});
    const int total = count + (it == directed.end() ? 0 : it->second);
    if (total == 1) ++s.boundary;
    if (total > 2) ++s.non_manifold;
  }
  return s;
}

// Signed volume enclosed by a closed mesh (divergence theorem); positive
// when the faces are oriented outwards.
double signed_volume(const TriangleMesh& m) {
  const auto v = m.vertices.to(torch::kFloat64);
  const auto a = v.index_select(0, m.faces.select(1, 0));
  const auto b = v.index_select(0, m.faces.select(1, 1));
  const auto c = v.index_select(0, m.faces.select(1, 2));
  return (a * torch::cross(b, c, 1)).sum().item<double>() / 6.0;
}

TEST(MarchingCubes, SphereVerticesLieOnTheSurface) {
  const auto mesh = extract_mesh(sphere_sdf, kMin, kMax, sphere_config());
  ASSERT_GT(mesh.num_faces(), 1000);
  const auto err = (mesh.vertices.norm(2, 1) - kRadius).abs().max().item<double>();
  EXPECT_LT(err, 0.1 * kVoxel);
}

TEST(MarchingCubes, SphereIsClosedWeldedAndOriented) {
  const auto mesh = extract_mesh(sphere_sdf, kMin, kMax, sphere_config());
  const EdgeStats s = edge_stats(mesh);
  EXPECT_EQ(s.boundary, 0);
  EXPECT_EQ(s.non_manifold, 0);
  EXPECT_EQ(s.misoriented, 0);
  // Welded, closed and orientable with the topology of a sphere: V - E + F = 2.
  EXPECT_EQ(mesh.num_vertices() - s.edges + mesh.num_faces(), 2);
  // Outward: every face normal points away from the centre, and the enclosed
  // volume is positive and close to the analytic one.
  const auto& v = mesh.vertices;
  const auto a = v.index_select(0, mesh.faces.select(1, 0));
  const auto b = v.index_select(0, mesh.faces.select(1, 1));
  const auto c = v.index_select(0, mesh.faces.select(1, 2));
  const auto n = torch::cross(b - a, c - a, 1);
  const auto centroid = (a + b + c) / 3;
  EXPECT_EQ((n * centroid).sum(1).le(0).sum().item<int64_t>(), 0);
  const double exact = 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  EXPECT_NEAR(signed_volume(mesh), exact, 0.01 * exact);
  // Vertex normals point along the radius.
  ASSERT_TRUE(mesh.normals.defined());
  const auto radial = v / v.norm(2, 1, true);
  EXPECT_GT((mesh.normals * radial).sum(1).min().item<double>(), 0.98);
}

TEST(MarchingCubes, InvalidCornersRemoveTriangles) {
  const auto full = extract_mesh(sphere_sdf, kMin, kMax, sphere_config());
  const float cut = 0.2f;
  SdfFunction partial = [cut](const torch::Tensor& p) {
    return SdfBatch{p.norm(2, 1) - static_cast<float>(kRadius), p.select(1, 0) < cut};
  };
  const auto mesh = extract_mesh(partial, kMin, kMax, sphere_config());
  EXPECT_GT(mesh.num_faces(), 0);
  EXPECT_LT(mesh.num_faces(), full.num_faces());
  // A cube with any corner at x >= cut is dropped, so no vertex reaches it.
  EXPECT_LT(mesh.vertices.select(1, 0).max().item<float>(), cut);
  EXPECT_GT(edge_stats(mesh).boundary, 0);  // the cut opens the surface
  // Non-finite values count as unobserved too.
  SdfFunction nan_half = [](const torch::Tensor& p) {
    auto s = p.norm(2, 1) - static_cast<float>(kRadius);
    return SdfBatch{torch::where(p.select(1, 2) > 0, torch::full_like(s, NAN), s), {}};
  };
  const auto lower = extract_mesh(nan_half, kMin, kMax, sphere_config());
  EXPECT_GT(lower.num_faces(), 0);
  EXPECT_LE(lower.vertices.select(1, 2).max().item<float>(), 0.0f);
}

TEST(MarchingCubes, ChunkingGivesTheSameMesh) {
  MarchingCubesConfig one = sphere_config();
  one.chunk_vertices = int64_t{1} << 30;
  const auto ref = extract_mesh(sphere_sdf, kMin, kMax, one);
  for (int64_t chunk : {int64_t{777}, int64_t{1681}, int64_t{5000}, int64_t{50000}}) {
    MarchingCubesConfig c = sphere_config();
    c.chunk_vertices = chunk;
    int64_t calls = 0, max_batch = 0;
    SdfFunction counted = [&](const torch::Tensor& p) {
      ++calls;
      max_batch = std::max(max_batch, p.size(0));
      return sphere_sdf(p);
    };
    const auto m = extract_mesh(counted, kMin, kMax, c);
    EXPECT_LE(max_batch, chunk);
    EXPECT_GT(calls, 1);
    ASSERT_TRUE(torch::equal(m.vertices, ref.vertices)) << "chunk " << chunk;
    ASSERT_TRUE(torch::equal(m.faces, ref.faces)) << "chunk " << chunk;
  }
}

// A 0.2 m mask over the box flagging the cells within `band` of the sphere.
CellMask sphere_cell_mask(double band) {
  CellMask mask;
  mask.origin = kMin;
  mask.voxel_size_m = 0.2;
  for (int a = 0; a < 3; ++a) mask.cells[a] = static_cast<int64_t>(std::ceil((kMax[a] - kMin[a]) / 0.2));
  for (int64_t x = 0; x < mask.cells[0]; ++x) {
    for (int64_t y = 0; y < mask.cells[1]; ++y) {
      for (int64_t z = 0; z < mask.cells[2]; ++z) {
        const Eigen::Vector3d c = kMin + 0.2 * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
        mask.flags.push_back(std::abs(c.norm() - kRadius) < band ? 1 : 0);
      }
    }
  }
  return mask;
}

TEST(MarchingCubes, CellMaskDecodesOnlyNearFlaggedCellsAndKeepsTheirSurface) {
  const auto ref = extract_mesh(sphere_sdf, kMin, kMax, sphere_config());
  int64_t evaluated = 0;
  SdfFunction counted = [&](const torch::Tensor& p) {
    evaluated += p.size(0);
    return sphere_sdf(p);
  };
  // Every corner of a lattice cube the surface crosses lies in a flagged
  // cell (half a mask cell's diagonal, 0.17 m, plus a cube's, 0.09 m): the
  // same mesh, from a fraction of the lattice.
  const CellMask mask = sphere_cell_mask(0.27);
  const auto m = extract_mesh(counted, kMin, kMax, sphere_config(), &mask);
  ASSERT_TRUE(torch::equal(m.faces, ref.faces));
  ASSERT_TRUE(torch::equal(m.vertices, ref.vertices));
  const int64_t lattice = 41 * 41 * 41;  // ceil(~2 m / 0.05) + 1 per axis
  EXPECT_LT(evaluated, lattice * 7 / 10);
  EXPECT_GT(evaluated, 0);

  // A mask of nothing decodes nothing and gives an empty mesh.
  CellMask none = mask;
  std::fill(none.flags.begin(), none.flags.end(), uint8_t{0});
  evaluated = 0;
  EXPECT_EQ(extract_mesh(counted, kMin, kMax, sphere_config(), &none).num_faces(), 0);
  EXPECT_EQ(evaluated, 0);

  // Too few flags for its cells is an error, not a read past the end.
  CellMask short_mask = mask;
  short_mask.flags.pop_back();
  EXPECT_THROW(extract_mesh(sphere_sdf, kMin, kMax, sphere_config(), &short_mask), std::exception);
}

TEST(MarchingCubes, VolumeEntryMatchesFunctionEntry) {
  // Lattice dims as extract_mesh computes them.
  const auto ref = extract_mesh(sphere_sdf, kMin, kMax, sphere_config());
  int64_t dims[3];
  for (int k = 0; k < 3; ++k) {
    dims[k] = static_cast<int64_t>(std::ceil((kMax[k] - kMin[k]) / kVoxel - 1e-9)) + 1;
  }
  auto ix = torch::arange(dims[0], torch::kFloat64) * kVoxel + kMin[0];
  auto iy = torch::arange(dims[1], torch::kFloat64) * kVoxel + kMin[1];
  auto iz = torch::arange(dims[2], torch::kFloat64) * kVoxel + kMin[2];
  auto grid = torch::meshgrid({ix, iy, iz}, "ij");
  auto pts = torch::stack({grid[0], grid[1], grid[2]}, -1).to(torch::kFloat32);
  auto sdf = pts.norm(2, -1) - static_cast<float>(kRadius);
  const auto m = extract_mesh_from_volume(sdf, {}, kMin, kVoxel);
  EXPECT_EQ(m.num_faces(), ref.num_faces());
  EXPECT_TRUE(torch::allclose(m.vertices, ref.vertices, 0, 1e-6));
  EXPECT_TRUE(torch::equal(m.faces, ref.faces));
}

TEST(MarchingCubes, EveryCaseIsClosedAndOriented) {
  // Each of the 256 corner patterns in the middle cube of a 4^3 lattice whose
  // outer shell is outside: the surface must come out closed and consistent.
  for (int code = 1; code < 255; ++code) {
    auto sdf = torch::ones({4, 4, 4}, torch::kFloat32);
    for (int k = 0; k < 8; ++k) {
      const float value = ((code >> k) & 1) ? -1.0f - 0.1f * k : 1.0f + 0.1f * k;
      sdf.index_put_({1 + (k & 1), 1 + ((k >> 1) & 1), 1 + ((k >> 2) & 1)}, value);
    }
    const auto m = extract_mesh_from_volume(sdf, {}, Eigen::Vector3d::Zero(), 1.0, 0.0, false);
    const EdgeStats s = edge_stats(m);
    ASSERT_GT(m.num_faces(), 0) << "case " << code;
    EXPECT_EQ(s.boundary, 0) << "case " << code;
    EXPECT_EQ(s.non_manifold, 0) << "case " << code;
    EXPECT_EQ(s.misoriented, 0) << "case " << code;
    EXPECT_GT(signed_volume(m), 0) << "case " << code;
  }
}

TEST(MarchingCubes, RandomFieldIsWatertight) {
  // Many ambiguous faces: the shared-face rule must keep neighbours consistent.
  torch::manual_seed(3);
  auto sdf = torch::rand({20, 18, 16}, torch::kFloat32) * 2 - 1;
  for (int d = 0; d < 3; ++d) {
    sdf.select(d, 0).fill_(1.0f);
    sdf.select(d, sdf.size(d) - 1).fill_(1.0f);
  }
  const auto m = extract_mesh_from_volume(sdf, {}, Eigen::Vector3d::Zero(), 0.1);
  ASSERT_GT(m.num_faces(), 1000);
  const EdgeStats s = edge_stats(m);
  EXPECT_EQ(s.boundary, 0);
  EXPECT_EQ(s.non_manifold, 0);
  EXPECT_EQ(s.misoriented, 0);
  EXPECT_GT(signed_volume(m), 0);
}

TEST(MarchingCubes, EmptyWhenNoCrossing) {
  SdfFunction outside = [](const torch::Tensor& p) {
    return SdfBatch{torch::ones({p.size(0)}), {}};
  };
  const auto m = extract_mesh(outside, kMin, kMax, sphere_config());
  EXPECT_EQ(m.num_vertices(), 0);
  EXPECT_EQ(m.num_faces(), 0);
  EXPECT_EQ(m.faces.size(1), 3);
}

TEST(MarchingCubes, ConfigJson) {
  const auto c = MarchingCubesConfig::from_json(
      Json{{"voxel_size_m", 0.02}, {"chunk_vertices", 1000}}, "mesh");
  EXPECT_DOUBLE_EQ(c.voxel_size_m, 0.02);
  EXPECT_EQ(c.chunk_vertices, 1000);
  EXPECT_EQ(MarchingCubesConfig::from_json(c.to_json(), "mesh").to_json(), c.to_json());
  EXPECT_THROW(MarchingCubesConfig::from_json(Json{{"voxel", 0.1}}, "mesh"), Error);
  try {
    MarchingCubesConfig::from_json(Json{{"voxel_size_m", -1.0}}, "mesh");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.voxel_size_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace higs
