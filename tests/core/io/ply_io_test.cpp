#include "core/io/ply_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

TriangleMesh random_mesh(int64_t nv, int64_t nf, bool colors, bool normals) {
  torch::manual_seed(7);
  TriangleMesh m;
  // Values with long mantissas so that a lossy text encoding would show.
  m.vertices = torch::randn({nv, 3}) * 123.456f;
  m.faces = torch::randint(0, nv, {nf, 3}, torch::kInt64);
  if (colors) m.colors = torch::randint(0, 256, {nv, 3}, torch::kInt64).to(torch::kUInt8);
  if (normals) {
    const auto n = torch::randn({nv, 3});
    m.normals = n / n.norm(2, 1, true);
  }
  return m;
}

void expect_same(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_TRUE(torch::equal(a.vertices, b.vertices));
  ASSERT_TRUE(torch::equal(a.faces, b.faces));
  ASSERT_EQ(a.colors.defined(), b.colors.defined());
  if (a.colors.defined()) {
    EXPECT_TRUE(torch::equal(a.colors, b.colors));
  }
  ASSERT_EQ(a.normals.defined(), b.normals.defined());
  if (a.normals.defined()) {
    EXPECT_TRUE(torch::equal(a.normals, b.normals));
  }
}

TEST(PlyIo, RoundTripIsExactInEveryFormat) {
  const std::string dir = test::temp_dir("ply_roundtrip");
  const auto mesh = random_mesh(500, 900, true, true);
  for (PlyFormat f : {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian,
                      PlyFormat::kBinaryBigEndian}) {
    PlyWriteOptions opt;
    opt.format = f;
    const std::string path = dir + "/mesh_" + std::to_string(static_cast<int>(f)) + ".ply";
    write_ply(path, mesh, opt);
    expect_same(mesh, read_ply(path));
  }
  // Without the optional attributes, and with them left out on request.
  const auto bare = random_mesh(50, 70, false, false);
  write_ply(dir + "/bare.ply", bare);
  expect_same(bare, read_ply(dir + "/bare.ply"));
  PlyWriteOptions no_extras;
  no_extras.write_colors = no_extras.write_normals = false;
  write_ply(dir + "/stripped.ply", mesh, no_extras);
  const auto stripped = read_ply(dir + "/stripped.ply");
  EXPECT_FALSE(stripped.colors.defined());
  EXPECT_FALSE(stripped.normals.defined());
  EXPECT_TRUE(torch::equal(stripped.vertices, mesh.vertices));
}

TEST(PlyIo, WritesTheStandardHeader) {
  const std::string dir = test::temp_dir("ply_header");
  write_ply(dir + "/m.ply", random_mesh(4, 2, true, true));
  const std::string bytes = read_file(dir + "/m.ply");
  const std::string expected =
      "ply\nformat binary_little_endian 1.0\ncomment written by HIGS\nelement vertex 4\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  ASSERT_EQ(bytes.substr(0, expected.size()), expected);
  // 4 vertices of 27 bytes, 2 faces of 13 bytes.
  EXPECT_EQ(bytes.size(), expected.size() + 4 * 27 + 2 * 13);
}

TEST(PlyIo, PointCloudHasNoFaces) {
  const std::string dir = test::temp_dir("ply_cloud");
  const auto pts = torch::rand({100, 3});
  const auto rgb = torch::randint(0, 256, {100, 3}, torch::kInt64).to(torch::kUInt8);
  write_point_cloud_ply(dir + "/c.ply", pts, rgb);
  EXPECT_EQ(read_file(dir + "/c.ply").find("element face"), std::string::npos);
  const auto back = read_ply(dir + "/c.ply");
  EXPECT_TRUE(torch::equal(back.vertices, pts));
  EXPECT_TRUE(torch::equal(back.colors, rgb));
  EXPECT_EQ(back.num_faces(), 0);
  EXPECT_EQ(back.faces.size(1), 3);
}

TEST(PlyIo, ReadsOtherTypesQuadsAndUnknownProperties) {
  const std::string dir = test::temp_dir("ply_types");
  // Big-endian doubles, an unknown scalar and list, uint indices, a quad and
  // an extra element.
  std::string s =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment test\r\nelement vertex 4\r\n"
      "property double x\r\nproperty double y\r\nproperty double z\r\nproperty short quality\r\n"
      "property float red\r\nproperty float green\r\nproperty float blue\r\n"
      "element face 1\r\nproperty uchar flags\r\nproperty list ushort uint vertex_indices\r\n"
      "property list uchar float texcoord\r\nelement edge 1\r\nproperty int vertex1\r\n"
      "property int vertex2\r\nend_header\r\n";
  auto put = [&s](const void* p, size_t n) {
    const char* c = static_cast<const char*>(p);
    for (size_t i = 0; i < n; ++i) s.push_back(c[n - 1 - i]);  // host little -> big
  };
  const double xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5}};
  for (int i = 0; i < 4; ++i) {
    for (double v : xyz[i]) put(&v, 8);
    const int16_t q = 7;
    put(&q, 2);
    for (float c : {1.0f, 0.5f, 0.0f}) put(&c, 4);
  }
  s.push_back(1);  // flags
  const uint16_t n = 4;
  put(&n, 2);
  for (uint32_t i : {0u, 1u, 2u, 3u}) put(&i, 4);
  s.push_back(2);
  for (float t : {0.25f, 0.75f}) put(&t, 4);
  for (int32_t e : {0, 1}) put(&e, 4);
  write_file_atomic(dir + "/t.ply", s);
  const auto m = read_ply(dir + "/t.ply");
  ASSERT_EQ(m.num_vertices(), 4);
  EXPECT_FLOAT_EQ(m.vertices[3][2].item<float>(), 0.5f);
  ASSERT_EQ(m.num_faces(), 2);  // the quad as a fan
  EXPECT_TRUE(torch::equal(m.faces, torch::tensor({0, 1, 2, 0, 2, 3}, torch::kInt64).view({2, 3})));
  EXPECT_TRUE(torch::equal(m.colors[0], torch::tensor({255, 128, 0}, torch::kUInt8)));
}

TEST(PlyIo, ErrorsNameTheFile) {
  const std::string dir = test::temp_dir("ply_errors");
  auto expect_error = [](const std::string& path, const std::string& what) {
    try {
      read_ply(path);
      FAIL() << "expected an error for " << path;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  expect_error(dir + "/missing.ply", "missing.ply");
  write_file_atomic(dir + "/notply.ply", "hello\n");
  expect_error(dir + "/notply.ply", "ply");
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_file_atomic(dir + "/short.ply", head + "0 0 0\n1 0 0\n");
  expect_error(dir + "/short.ply", "truncated");
  write_file_atomic(dir + "/badidx.ply", head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
  expect_error(dir + "/badidx.ply", "vertex 9");
  write_file_atomic(dir + "/badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"
                                          "property quad x\nend_header\n0\n");
  expect_error(dir + "/badtype.ply", "line 4");
}

TEST(PlyIo, ReadsTheStanfordBunny) {
  HIGS_REQUIRE_DATA(dir, "stanford-bunny");
  // Zippered reconstruction: ASCII, extra confidence/intensity properties.
  const auto zipper = read_ply(dir + "/reconstruction/bun_zipper.ply");
  EXPECT_EQ(zipper.num_vertices(), 35947);
  EXPECT_EQ(zipper.num_faces(), 69451);
  const auto lo = std::get<0>(zipper.vertices.min(0));
  const auto hi = std::get<0>(zipper.vertices.max(0));
  const double extent = (hi - lo).max().item<double>();
  EXPECT_GT(extent, 0.1);  // about 0.15 m across
  EXPECT_LT(extent, 0.25);
  // A range scan: vertices plus a `range_grid` element of lists, no faces.
  const auto scan = read_ply(dir + "/data/bun000.ply");
  EXPECT_EQ(scan.num_vertices(), 40256);
  EXPECT_EQ(scan.num_faces(), 0);
  EXPECT_TRUE(torch::isfinite(scan.vertices).all().item<bool>());
}

TEST(PlyIo, ReadsTheReplicaMesh) {
  HIGS_REQUIRE_DATA(dir, "replica-office0");
  const std::string path = dir + "/office0_mesh.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  const auto m = read_ply(path);
  EXPECT_EQ(m.num_vertices(), 25149);
  EXPECT_EQ(m.num_faces(), 50000);
  ASSERT_TRUE(m.colors.defined());  // RGBA: alpha skipped
  const auto lo = std::get<0>(m.vertices.min(0));
  const auto hi = std::get<0>(m.vertices.max(0));
  // README bounding box: x[-2.0,2.4] y[-3.2,1.9] z[-1.2,1.8] m.
  EXPECT_NEAR(lo[0].item<float>(), -2.0, 0.1);
  EXPECT_NEAR(hi[1].item<float>(), 1.9, 0.1);
  EXPECT_NEAR(lo[2].item<float>(), -1.2, 0.1);
  // Re-written in our format it reads back identically.
  const std::string out = test::temp_dir("ply_replica") + "/office0.ply";
  write_ply(out, m);
  const auto back = read_ply(out);
  EXPECT_TRUE(torch::equal(back.vertices, m.vertices));
  EXPECT_TRUE(torch::equal(back.faces, m.faces));
  EXPECT_TRUE(torch::equal(back.colors, m.colors));
}

}  // namespace
}  // namespace higs
