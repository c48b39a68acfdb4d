// higs_infer query / mesh / eval on an analytic sphere map (models/sdf_fixtures.h):
// the field is the interpolated exact sphere SDF, so values, gradients,
// the mesh radius and the metrics have known answers.
#include <gtest/gtest.h>

#include <fstream>

#include "core/base/config.h"
#include "core/base/file_util.h"
#include "core/io/npy_io.h"
#include "core/io/ply_io.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

struct SphereFiles {
  std::string dir, map, decoder;
  test::Sphere sphere;
};

SphereFiles write_sphere(const std::string& name, double observed_max_x = 2.0) {
  SphereFiles f;
  f.dir = test::temp_dir(name);
  f.map = f.dir + "/sphere.higs";
  f.decoder = f.dir + "/decoder.pt";
  SdfMap map = test::sphere_map(f.sphere, observed_max_x);
  save_sdf_map(f.map, map);
  save_sdf_decoder(f.decoder, map.field()->decoder());
  return f;
}

std::string infer(const SphereFiles& f, const std::string& args) {
  return test::bin("higs_infer") + " " + args + " --decoder " + f.decoder;
}

// Distances of the vertices from the sphere centre.
torch::Tensor radii(const TriangleMesh& mesh, const test::Sphere& s) {
  const auto c = torch::tensor({s.center.x(), s.center.y(), s.center.z()}, torch::kFloat32);
  return (mesh.vertices - c).norm(2, 1);
}

TEST(SdfCli, MeshIsTheSphere) {
  const SphereFiles f = write_sphere("cli_mesh");
  const std::string out = f.dir + "/mesh.ply";
  auto r = test::run_command(infer(f, "mesh --map " + f.map + " --out " + out + " --voxel 0.04"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TriangleMesh mesh = read_ply(out);
  ASSERT_GT(mesh.num_faces(), 500);
  const auto d = radii(mesh, f.sphere) - f.sphere.radius;
  // Trilinear interpolation of |x| at 0.1 m vertices bends the surface by a few mm.
  EXPECT_LT(d.abs().mean().item<double>(), 0.005);
  EXPECT_LT(d.abs().max().item<double>(), 0.015);
  const Json cfg = load_json_file(out + ".config.json");
  EXPECT_DOUBLE_EQ(cfg["mesh"]["voxel_size_m"].get<double>(), 0.04);
  EXPECT_EQ(cfg["input"]["map"], f.map);
}

TEST(SdfCli, MeshStaysInObservedSpace) {
  const SphereFiles f = write_sphere("cli_mesh_observed", 0.2);
  const std::string out = f.dir + "/mesh.ply";
  auto r = test::run_command(infer(f, "mesh --map " + f.map + " --out " + out +
                                          " --set mesh.voxel_size_m=0.05"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TriangleMesh mesh = read_ply(out);
  ASSERT_GT(mesh.num_faces(), 100);
  // Cubes need all 8 corners observed; a corner is observed when its whole
  // 0.1 m observed cell is, i.e. x <= 0.2.
  EXPECT_LE(mesh.vertices.select(1, 0).max().item<double>(), 0.2 + 1e-4);
  EXPECT_LT(mesh.vertices.select(1, 0).min().item<double>(), -0.4);
  EXPECT_DOUBLE_EQ(load_json_file(out + ".config.json")["mesh"]["voxel_size_m"].get<double>(), 0.05);
}

TEST(SdfCli, QueryGivesDistanceAndUnitGradient) {
  const SphereFiles f = write_sphere("cli_query");
  const auto& c = f.sphere.center;
  // Points along a few directions at known distances from the centre.
  const std::vector<Eigen::Vector3d> dirs = {
      {1, 0, 0}, {0, -1, 0}, {0, 0, 1}, Eigen::Vector3d(1, 1, 1).normalized(),
      Eigen::Vector3d(-1, 0.5, -0.3).normalized()};
  const std::vector<double> dist = {0.35, 0.45, 0.62, 0.8};
  std::string text = "# x y z\n";
  std::vector<double> expected;
  std::vector<Eigen::Vector3d> expected_dir;
  for (const auto& d : dirs) {
    for (double s : dist) {
      const Eigen::Vector3d p = c + s * d;
      text += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
      expected.push_back(s - f.sphere.radius);
      expected_dir.push_back(d);
    }
  }
  write_file_atomic(f.dir + "/points.txt", text);
  for (const std::string ext : {".csv", ".npy", ".txt"}) {
    const std::string out = f.dir + "/sdf" + ext;
    auto r = test::run_command(infer(f, "query --map " + f.map + " --points " + f.dir +
                                            "/points.txt --out " + out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::vector<std::vector<double>> rows;
    if (ext == ".npy") {
      const auto t = read_npy(out).to(torch::kFloat64);
      ASSERT_EQ(t.size(1), 8);
      for (int64_t i = 0; i < t.size(0); ++i) {
        rows.emplace_back(t[i].data_ptr<double>(), t[i].data_ptr<double>() + 8);
      }
    } else {
      std::ifstream in(out);
      std::string line;
      std::getline(in, line);
      EXPECT_NE(line.find(ext == ".csv" ? "x,y,z,sdf,gx,gy,gz,observed" : "# x y z sdf gx gy gz observed"),
                std::string::npos)
          << line;
      while (std::getline(in, line)) {
        for (auto& ch : line) ch = ch == ',' ? ' ' : ch;
        std::istringstream s(line);
        std::vector<double> row;
        double v;
        while (s >> v) row.push_back(v);
        rows.push_back(row);
      }
    }
    ASSERT_EQ(rows.size(), expected.size()) << ext;
    for (size_t i = 0; i < rows.size(); ++i) {
      ASSERT_EQ(rows[i].size(), 8u);
      EXPECT_NEAR(rows[i][3], expected[i], 0.01) << ext << " row " << i;
      const Eigen::Vector3d g(rows[i][4], rows[i][5], rows[i][6]);
      EXPECT_NEAR(g.norm(), 1.0, 0.06) << ext << " row " << i;
      EXPECT_GT(g.normalized().dot(expected_dir[i]), 0.98) << ext << " row " << i;
      EXPECT_EQ(rows[i][7], 1.0);
    }
  }
}

TEST(SdfCli, QueryReadsPlyAndNpyPoints) {
  const SphereFiles f = write_sphere("cli_query_inputs");
  const auto pts = torch::tensor({{0.55f, -0.03f, 0.02f}, {0.05f, 0.77f, 0.02f}, {3.f, 0.f, 0.f}});
  write_point_cloud_ply(f.dir + "/points.ply", pts);
  write_npy(f.dir + "/points.npy", pts);
  for (const std::string in : {"points.ply", "points.npy"}) {
    const std::string out = f.dir + "/" + in + ".out.npy";
    auto r = test::run_command(infer(f, "query --no-gradient --map " + f.map + " --points " +
                                            f.dir + "/" + in + " --out " + out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto t = read_npy(out);
    ASSERT_EQ(t.dim(), 2);
    ASSERT_EQ(t.size(0), 3);
    ASSERT_EQ(t.size(1), 5);
    EXPECT_NEAR(t[0][3].item<double>(), 0.0, 0.01);
    EXPECT_NEAR(t[1][3].item<double>(), 0.3, 0.01);
    EXPECT_TRUE(torch::allclose(t.slice(1, 0, 3), pts));
  }
  auto r = test::run_command(infer(f, "query --map " + f.map + " --points " + f.dir +
                                          "/decoder.pt --out " + f.dir + "/bad.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("decoder.pt"), std::string::npos) << r.output;
}

TEST(SdfCli, EvalOfAMeshAgainstItself) {
  const SphereFiles f = write_sphere("cli_eval");
  const std::string mesh = f.dir + "/mesh.ply";
  auto r = test::run_command(infer(f, "mesh --map " + f.map + " --out " + mesh + " --voxel 0.05"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string out = f.dir + "/metrics.json";
  r = test::run_command(test::bin("higs_infer") + " eval --mesh " + mesh + " --gt " + mesh +
                        " --out " + out + " --threshold 0.02");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("eval: chamfer-L1"), std::string::npos) << r.output;
  Json m = load_json_file(out);
  // Both meshes are sampled independently (seeds differ), so the distances
  // are about half the sample spacing (~2 mm at 200k samples on this sphere).
  EXPECT_LT(m["chamfer_l1_m"].get<double>(), 0.004);
  EXPECT_DOUBLE_EQ(m["fscore"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(m["fscore_threshold_m"].get<double>(), 0.02);
  for (const char* k : {"accuracy_m", "completeness_m", "precision", "recall"}) EXPECT_TRUE(m.contains(k)) << k;

  // A point cloud against itself: exactly zero.
  const TriangleMesh tm = read_ply(mesh);
  write_point_cloud_ply(f.dir + "/cloud.ply", tm.vertices);
  r = test::run_command(test::bin("higs_infer") + " eval --mesh " + f.dir + "/cloud.ply --gt " +
                        f.dir + "/cloud.ply --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  m = load_json_file(out);
  EXPECT_EQ(m["chamfer_l1_m"].get<double>(), 0.0);
  EXPECT_EQ(m["fscore"].get<double>(), 1.0);
}

TEST(SdfCli, EvalAgainstAShiftedSphereAndObservedRegion) {
  const SphereFiles f = write_sphere("cli_eval_shift");
  const std::string mesh = f.dir + "/mesh.ply";
  ASSERT_EQ(test::run_command(infer(f, "mesh --map " + f.map + " --out " + mesh + " --voxel 0.05"))
                .exit_code, 0);
  TriangleMesh shifted = read_ply(mesh);
  shifted.vertices = shifted.vertices + torch::tensor({0.03f, 0.f, 0.f});
  write_ply(f.dir + "/shifted.ply", shifted);
  const std::string out = f.dir + "/metrics.json";
  auto r = test::run_command(test::bin("higs_infer") + " eval --mesh " + mesh + " --gt " + f.dir +
                             "/shifted.ply --out " + out + " --set eval.num_samples=100000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Json m = load_json_file(out);
  // Shift s along x: the nearest-surface distance is about s |n_x|, whose
  // mean over a sphere is s / 2, plus a few mm of sample spacing.
  EXPECT_NEAR(m["chamfer_l1_m"].get<double>(), 0.016, 0.005);
  EXPECT_GT(m["fscore"].get<double>(), 0.99);  // every distance < 3 cm < 5 cm
  // Observed = the +x half: completeness / recall count only gt there.
  const auto& v = shifted.vertices;
  const auto half = v.index({v.select(1, 0) > 0.1f});
  write_point_cloud_ply(f.dir + "/observed.ply", half);
  r = test::run_command(test::bin("higs_infer") + " eval --mesh " + mesh + " --gt " + f.dir +
                        "/shifted.ply --observed " + f.dir + "/observed.ply --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  m = load_json_file(out);
  EXPECT_LT(m["num_gt_evaluated"].get<int64_t>(), m["num_gt_points"].get<int64_t>());
}

}  // namespace
}  // namespace higs
