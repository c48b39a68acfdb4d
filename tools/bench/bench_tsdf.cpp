// TSDF fusion baseline and the mesh rasteriser on synthetic rooms: per
// scene, fusion time, map memory and reconstruction quality (observed
// region) at each voxel size, measured on the same frames in the same run;
// then the rasteriser on the fused mesh and on a ~1M-triangle sphere.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <cmath>
#include <cstdio>

#include "bench_util.h"
#include "core/base/runtime.h"
#include "core/data/synth_dataset.h"
#include "core/geometry/eigen_bridge.h"
#include "core/base/file_util.h"
#include "core/io/image_write.h"
#include "core/mesh/mesh_metrics.h"
#include "core/viz/mesh_render.h"
#include "core/io/ply_io.h"
#include "core/viz/sdf_slice.h"
#include "core/base/clock.h"
#include "core/synth/sdf.h"
#include "slam/baselines/tsdf_fusion.h"

namespace {

using higs::bench::Clock;
using higs::bench::seconds_since;

// Latitude-longitude sphere of radius 1 with 2 n^2 triangles (poles pinched).
higs::TriangleMesh uv_sphere(int64_t n) {
  const auto opt = torch::TensorOptions().dtype(torch::kFloat32);
  const torch::Tensor th = torch::linspace(0, M_PI, n + 1, opt).view({-1, 1});
  const torch::Tensor ph = torch::linspace(0, 2 * M_PI, n + 1, opt).view({1, -1});
  higs::TriangleMesh m;
  m.vertices = torch::stack({torch::sin(th) * torch::cos(ph), torch::sin(th) * torch::sin(ph),
                             torch::cos(th).expand({n + 1, n + 1})},
                            2)
                   .view({-1, 3});
  const torch::Tensor i = torch::arange(n).view({-1, 1}), j = torch::arange(n).view({1, -1});
  const torch::Tensor a = (i * (n + 1) + j).flatten(), b = a + 1, c = a + n + 1, d = c + 1;
  m.faces = torch::cat({torch::stack({a, c, b}, 1), torch::stack({b, c, d}, 1)});
  return m;
}

torch::Tensor observed_points(const std::vector<higs::Frame>& frames, int stride) {
  std::vector<torch::Tensor> parts;
  for (size_t k = 0; k < frames.size(); k += stride) {
    const higs::Frame& f = frames[k];
    const Eigen::Matrix3d R = f.T_world_sensor.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = f.T_world_sensor.topRightCorner<3, 1>();
    parts.push_back(torch::matmul(f.camera.unproject(f.depth), higs::to_tensor(R, torch::kFloat32).t()) +
                    torch::tensor({t.x(), t.y(), t.z()}, torch::kFloat32));
  }
  return torch::cat(parts);
}

// Mesh, oblique render and a TSDF slice at 1 m height (observed voxels only).
void save_pictures(const std::string& dir, uint64_t seed, double voxel, const higs::TsdfVolume& vol,
                   const higs::TriangleMesh& mesh) {
  char stem[128];
  std::snprintf(stem, sizeof(stem), "%s/tsdf_%llu_%03dcm", dir.c_str(),
                static_cast<unsigned long long>(seed), static_cast<int>(std::lround(voxel * 100)));
  higs::make_dirs(dir);
  higs::write_ply(std::string(stem) + ".ply", mesh);
  higs::MeshRenderConfig rc;
  const higs::PinholeCamera cam = rc.camera();
  higs::write_image(std::string(stem) + "_render.png",
                    higs::render_mesh(mesh, cam, higs::default_mesh_view(mesh, cam, higs::MeshView::kOblique), rc).image);
  // Nearest-voxel lookup of the fused field for the slice.
  const auto lookup = [&vol](const torch::Tensor& p, const torch::Tensor& grid) {
    const auto& o = vol.origin();
    const auto d = vol.dims();
    const torch::Tensor origin = torch::tensor({o.x(), o.y(), o.z()}, torch::kFloat32);
    const torch::Tensor idx = torch::round((p - origin) / static_cast<float>(vol.config().voxel_size_m)).to(torch::kLong);
    const torch::Tensor i = idx.select(1, 0).clamp(0, d[0] - 1), j = idx.select(1, 1).clamp(0, d[1] - 1),
                        k = idx.select(1, 2).clamp(0, d[2] - 1);
    return grid.index({i, j, k});
  };
  const auto& o = vol.origin();
  const auto d = vol.dims();
  const Eigen::Vector3d hi = o + vol.config().voxel_size_m * Eigen::Vector3d(d[0] - 1, d[1] - 1, d[2] - 1);
  higs::write_sdf_slice_png(
      std::string(stem) + "_slice.png",
      [&](const torch::Tensor& p) { return lookup(p, vol.tsdf()); }, o, hi, 1.0, 0.02,
      [&](const torch::Tensor& p) { return lookup(p, vol.weight()) > 0; }, vol.config().truncation_m());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_tsdf");
  std::vector<uint64_t> seeds{1000};
  std::vector<double> voxels{0.1, 0.02};
  int64_t frames_n = 100, sphere_n = 708;
  int width = 320, height = 240;
  higs::bench::BenchOptions bo;
  std::string save_dir, open3d = "auto";
  app.add_option("--seeds", seeds, "synthetic scene seeds")->capture_default_str();
  app.add_option("--voxels", voxels, "voxel sizes (m)")->capture_default_str();
  app.add_option("--frames", frames_n, "frames per scene")->capture_default_str();
  app.add_option("--width", width, "frame width")->capture_default_str();
  app.add_option("--height", height, "frame height")->capture_default_str();
  app.add_option("--sphere-n", sphere_n, "render test sphere: 2 n^2 triangles")->capture_default_str();
  higs::bench::add_bench_options(app, bo);
  app.add_option("--open3d", open3d, "Open3D cross-check rows: auto (when python3-open3d is installed) or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "none"}));
  app.add_option("--save", save_dir, "write each fused mesh (PLY), its render and a TSDF slice here");
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
  torch::NoGradGuard no_grad;
  const std::string work_dir =
      save_dir.empty()
          ? (std::filesystem::temp_directory_path() / ("higs_bench_tsdf_" + std::to_string(::getpid()))).string()
          : save_dir;

  higs::Json rows = higs::Json::array();
  // Memory: block = the 8^3-voxel blocks holding data (what block-sparse
  // TSDFs allocate), dense = the whole box as this baseline stores it.
  std::printf("%-6s %-16s %-7s %9s %9s %10s %10s %9s %9s %9s\n", "scene", "method", "voxel_m", "frames",
              "time_s", "block_MB", "dense_MB", "chamf_cm", "fscore%", "faces");
  higs::TriangleMesh fine_mesh;
  for (uint64_t seed : seeds) {
    higs::SynthDatasetConfig sc;
    sc.seed = seed;
    sc.frames = frames_n;
    sc.features = false;
    sc.utterances = false;
    sc.render.width = width;
    sc.render.height = height;
    const higs::SynthDataset ds(sc);
    std::vector<higs::Frame> frames;
    for (int64_t i = 0; i < ds.size(); ++i) frames.push_back(ds.frame(i));
    const torch::Tensor observed = observed_points(frames, 5);
    if (!save_dir.empty()) {
      // Ground truth for comparison: the exact SDF slice and the mesh render.
      const higs::TriangleMesh& gt = *ds.ground_truth()->mesh;
      const torch::Tensor v = gt.vertices;
      const Eigen::Vector3d lo(v.select(1, 0).min().item<double>(), v.select(1, 1).min().item<double>(),
                               v.select(1, 2).min().item<double>());
      const Eigen::Vector3d hi(v.select(1, 0).max().item<double>(), v.select(1, 1).max().item<double>(),
                               v.select(1, 2).max().item<double>());
      const std::string stem = save_dir + "/gt_" + std::to_string(seed);
      higs::make_dirs(save_dir);
      higs::write_sdf_slice_png(
          stem + "_slice.png", [&ds](const torch::Tensor& p) { return higs::synth::scene_sdf(ds.scene(), p); },
          lo, hi, 1.0, 0.02, {}, 1.0);
      higs::MeshRenderConfig rc;
      const higs::PinholeCamera cam = rc.camera();
      higs::write_image(stem + "_render.png",
                        higs::render_mesh(gt, cam, higs::default_mesh_view(gt, cam, higs::MeshView::kOblique), rc).image);
    }
    for (double voxel : voxels) {
      higs::TsdfFusionConfig tc;
      tc.voxel_size_m = voxel;
      const auto t0 = Clock::now();
      const higs::TsdfVolume vol = higs::fuse_frames(frames, tc);
      const double fuse_s = seconds_since(t0);
      const auto t1 = Clock::now();
      const higs::TriangleMesh mesh = vol.extract_mesh();
      const double mesh_s = seconds_since(t1);
      const auto m = higs::evaluate_mesh_observed(mesh, *ds.ground_truth()->mesh, {}, observed);
      const int64_t blocks = vol.allocated_blocks();
      const int64_t block_bytes = higs::TsdfVolume::block_sparse_bytes(blocks);
      std::printf("%-6llu %-16s %-7.3f %9lld %9.2f %10.2f %10.1f %9.2f %9.1f %9lld\n",
                  static_cast<unsigned long long>(seed), "tsdf", voxel, static_cast<long long>(frames_n),
                  fuse_s, block_bytes / 1e6, vol.memory_bytes() / 1e6, 100 * m.chamfer_l1_m, 100 * m.fscore,
                  static_cast<long long>(mesh.num_faces()));
      rows.push_back({{"seed", seed}, {"method", "tsdf"}, {"voxel_size_m", voxel}, {"frames", frames_n},
                      {"fusion_s", fuse_s}, {"mesh_s", mesh_s}, {"memory_bytes", block_bytes},
                      {"blocks", blocks}, {"dense_memory_bytes", vol.memory_bytes()},
                      {"metrics", m.to_json()}, {"faces", mesh.num_faces()}});
      if (open3d == "auto") {
        const std::string dir = work_dir + "/open3d_" + std::to_string(seed);
        const higs::bench::Open3dTsdf o3d =
            higs::bench::run_open3d_tsdf(ds, voxel, tc.truncation_m(), tc.max_depth_m, dir);
        if (!o3d.available) {
          std::printf("%-6llu %-16s skipped: %s\n", static_cast<unsigned long long>(seed), "open3d", o3d.skipped.c_str());
        } else {
          const auto mo = higs::evaluate_mesh_observed(o3d.mesh, *ds.ground_truth()->mesh, {}, observed);
          std::printf("%-6llu %-16s %-7.3f %9lld %9.2f %10.2f %10s %9.2f %9.1f %9lld\n",
                      static_cast<unsigned long long>(seed), "open3d scalable", voxel,
                      static_cast<long long>(frames_n), o3d.scalable_fusion_s, o3d.block_memory_bytes / 1e6, "-",
                      100 * mo.chamfer_l1_m, 100 * mo.fscore, static_cast<long long>(o3d.mesh.num_faces()));
          rows.push_back({{"seed", seed}, {"method", "open3d"}, {"voxel_size_m", voxel}, {"frames", frames_n},
                          {"fusion_s", o3d.scalable_fusion_s}, {"memory_bytes", o3d.block_memory_bytes},
                          {"blocks", o3d.blocks}, {"metrics", mo.to_json()}, {"faces", o3d.mesh.num_faces()}});
        }
      }
      if (voxel == voxels.back()) fine_mesh = mesh;
      if (!save_dir.empty()) save_pictures(save_dir, seed, voxel, vol, mesh);
    }
  }

  higs::MeshRenderConfig rc;
  const higs::PinholeCamera cam = rc.camera();
  higs::Json renders = higs::Json::array();
  const higs::TriangleMesh sphere = uv_sphere(sphere_n);
  std::printf("\n%-28s %12s %10s\n", "render 640x480", "faces", "time_s");
  for (const auto& [name, mesh] :
       std::vector<std::pair<std::string, const higs::TriangleMesh*>>{{"fused room (finest)", &fine_mesh},
                                                                      {"uv sphere", &sphere}}) {
    const Eigen::Matrix4d T = higs::default_mesh_view(*mesh, cam, higs::MeshView::kOblique);
    higs::render_mesh(*mesh, cam, T, rc);  // warm-up
    const auto t0 = Clock::now();
    const higs::MeshRender r = higs::render_mesh(*mesh, cam, T, rc);
    const double s = seconds_since(t0);
    std::printf("%-28s %12lld %10.3f\n", name.c_str(), static_cast<long long>(mesh->num_faces()), s);
    renders.push_back({{"mesh", name}, {"faces", mesh->num_faces()}, {"render_s", s}});
  }
  higs::bench::write_json(bo.json_file, {{"threads", torch::get_num_threads()}, {"width", width},
                                         {"height", height}, {"tsdf", rows}, {"render", renders}});
  return 0;
  });
}
