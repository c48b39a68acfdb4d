// SDF mapping against its baselines on the same frames in the same run:
// HIGS (grid features through the pre-trained decoder, 20 epochs), the
// iSDF-style MLP (positional encoding, 4x256 Softplus, no pre-training, 100
// epochs, the same rays, samples and costs) and classical TSDF fusion at
// 0.1 m and 0.02 m voxels, on held-out synthetic rooms (100 noisy frames,
// ground-truth poses) and on Replica office0 when ../shared/data is present.
// Per scene and method: mapping time, Chamfer-L1, F-score@5cm and map memory,
// all evaluated inside the observed region (core/mesh_metrics.h). Results
// are written to the JSON file after every row, so an interrupted run keeps
// what it measured.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <thread>
#include <filesystem>
#include <map>
#include <memory>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/base/runtime.h"
#include "core/data/replica.h"
#include "core/data/synth_dataset.h"
#include "core/base/file_util.h"
#include "core/io/image_write.h"
#include "core/mesh/mesh_metrics.h"
#include "core/viz/mesh_render.h"
#include "core/io/ply_io.h"
#include "core/viz/sdf_slice.h"
#include "core/base/clock.h"
#include "models/decoders/sdf_decoder.h"
#include "slam/mapping/local_mapper.h"
#include "slam/baselines/mlp_mapper.h"
#include "models/fields/sdf_map_mesh.h"
#include "slam/baselines/tsdf_fusion.h"

namespace {

using higs::bench::Clock;
using higs::bench::seconds_since;

struct Scene {
  std::string name;
  bool synthetic = true;
  std::unique_ptr<higs::Dataset> dataset;
};

struct Options {
  std::vector<uint64_t> seeds{0, 1, 2, 3, 4};
  int64_t frames = 100;
  int width = 320, height = 240;
  higs::bench::BenchOptions bench;  // --threads, --json
  std::string replica = "auto", decoder, save_dir;
  std::string init = higs::LocalMappingConfig{}.initialisation, encoder_dir;
  std::vector<std::string> methods{"higs", "mlp", "tsdf"};
  std::string open3d = "auto";  // Open3D cross-check rows beside the TSDF ones
  int higs_epochs = 20, mlp_epochs = 100;
  std::vector<double> tsdf_voxels{0.1, 0.02};
  double mesh_voxel_m = 0.02;
};

// One measured (scene, method) pair.
struct Row {
  std::string scene, method;
  bool synthetic = true;
  double map_s = 0, mesh_s = 0, memory_bytes = 0;
  higs::ReconstructionMetrics metrics;
  higs::Json extra;
  higs::Json to_json() const {
    return {{"scene", scene},   {"method", method},  {"synthetic", synthetic},
            {"map_s", map_s},   {"mesh_s", mesh_s},  {"memory_bytes", memory_bytes},
            {"metrics", metrics.to_json()}, {"extra", extra}};
  }
};

std::vector<Scene> open_scenes(const Options& o) {
  std::vector<Scene> scenes;
  for (uint64_t seed : o.seeds) {
    higs::SynthDatasetConfig sc;
    sc.seed = seed;
    sc.frames = o.frames;
    sc.features = false;
    sc.utterances = false;
    sc.render.width = o.width;
    sc.render.height = o.height;
    scenes.push_back({"synth:" + std::to_string(seed), true, std::make_unique<higs::SynthDataset>(sc)});
  }
  std::string replica = o.replica;
  if (replica == "auto") {
    const char* data = std::getenv("HIGS_DATA_DIR");
    const std::string root = data && *data ? data : "../shared/data";
    replica = root + "/replica-office0";
    if (!std::filesystem::exists(replica)) {
      std::printf("(replica-office0 not found under '%s': synthetic rooms only)\n", root.c_str());
      replica = "none";
    }
  }
  if (replica != "none") scenes.push_back({"replica-office0", false, std::make_unique<higs::ReplicaDataset>(replica)});
  return scenes;
}

void save_outputs(const Options& o, const Row& r, const higs::TriangleMesh& mesh,
                  const higs::PointFunction& sdf, const higs::GridSpec& box) {
  if (o.save_dir.empty()) return;
  std::string stem = r.scene + "_" + r.method;
  for (char& ch : stem) ch = (ch == ':' || ch == '.') ? '_' : ch;
  const std::string base = o.save_dir + "/" + stem;
  higs::make_dirs(o.save_dir);
  higs::write_ply(base + ".ply", mesh);
  higs::MeshRenderConfig rc;
  const higs::PinholeCamera cam = rc.camera();
  if (mesh.num_faces() > 0) {
    higs::write_image(base + "_render.png",
                      higs::render_mesh(mesh, cam, higs::default_mesh_view(mesh, cam, higs::MeshView::kOblique), rc).image);
  }
  if (sdf) {
    const double z = box.bounds_min.z() + 0.4 * (box.bounds_max.z() - box.bounds_min.z());
    higs::write_sdf_slice_png(base + "_slice.png", sdf, box.bounds_min, box.bounds_max, z, 0.02);
  }
}

void print_row(const Row& r) {
  std::printf("%-16s %-16s %9.2f %8.2f %9.2f %8.1f %10.3f\n", r.scene.c_str(), r.method.c_str(),
              r.map_s, r.mesh_s, 100 * r.metrics.chamfer_l1_m, 100 * r.metrics.fscore,
              r.memory_bytes / 1e6);
  std::fflush(stdout);
}

bool wants(const Options& o, const std::string& m) {
  return std::find(o.methods.begin(), o.methods.end(), m) != o.methods.end();
}

// Means per method over the synthetic rooms and the targets: HIGS F-score >=
// 85 %, Chamfer <= 3 cm, >= 20x faster than the MLP at equal or better
// Chamfer (over the rooms both ran), map <= 1/10 of the 2 cm TSDF (per room).
higs::Json summarise(const std::vector<Row>& rows) {
  std::map<std::string, std::vector<const Row*>> by_method;
  std::map<std::string, std::map<std::string, const Row*>> by_scene;
  for (const auto& r : rows) {
    if (!r.synthetic) continue;
    by_method[r.method].push_back(&r);
    by_scene[r.scene][r.method] = &r;
  }
  higs::Json s = {{"means", higs::Json::object()}};
  std::printf("\nmean over synthetic rooms\n%-16s %6s %9s %9s %8s %10s\n", "method", "rooms", "map_s",
              "chamf_cm", "F@5cm%", "memory_MB");
  for (const auto& [method, list] : by_method) {
    double t = 0, c = 0, f = 0, m = 0;
    for (const Row* r : list) {
      t += r->map_s, c += r->metrics.chamfer_l1_m, f += r->metrics.fscore, m += r->memory_bytes;
    }
    const double n = double(list.size());
    std::printf("%-16s %6zu %9.2f %9.2f %8.1f %10.3f\n", method.c_str(), list.size(), t / n,
                100 * c / n, 100 * f / n, m / n / 1e6);
    s["means"][method] = {{"rooms", list.size()}, {"map_s", t / n}, {"chamfer_l1_m", c / n},
                          {"fscore", f / n},      {"memory_bytes", m / n}};
  }
  // Paired ratios over the rooms where both methods ran.
  double t_higs = 0, t_mlp = 0, c_higs = 0, c_mlp = 0, worst_memory = 0;
  int paired = 0, memory_pairs = 0;
  double vbg_map = 0, vbg_mesh = 0, vbg_memory = 0;  // HIGS / Open3D VoxelBlockGrid 2 cm
  int vbg_pairs = 0;
  for (const auto& [scene, m] : by_scene) {
    if (m.count("higs") && m.count("mlp")) {
      ++paired;
      t_higs += m.at("higs")->map_s, t_mlp += m.at("mlp")->map_s;
      c_higs += m.at("higs")->metrics.chamfer_l1_m, c_mlp += m.at("mlp")->metrics.chamfer_l1_m;
    }
    if (m.count("higs") && m.count("tsdf_2cm")) {
      ++memory_pairs;
      worst_memory = std::max(worst_memory, m.at("higs")->memory_bytes / m.at("tsdf_2cm")->memory_bytes);
    }
    if (m.count("higs") && m.count("open3d_vbg_2cm")) {
      const Row& h = *m.at("higs");
      const Row& v = *m.at("open3d_vbg_2cm");
      ++vbg_pairs;
      vbg_map += h.map_s / v.map_s, vbg_mesh += h.mesh_s / v.mesh_s;
      vbg_memory = std::max(vbg_memory, h.memory_bytes / v.memory_bytes);
    }
  }
  std::printf("\ntargets (synthetic rooms)\n");
  if (s["means"].contains("higs")) {
    const auto& h = s["means"]["higs"];
    const double f = h["fscore"].get<double>(), c = h["chamfer_l1_m"].get<double>();
    std::printf("  HIGS F-score %.1f %% (>= 85): %s\n", 100 * f, f >= 0.85 ? "met" : "MISSED");
    std::printf("  HIGS Chamfer %.2f cm (<= 3): %s\n", 100 * c, c <= 0.03 ? "met" : "MISSED");
    s["targets"]["fscore_met"] = f >= 0.85;
    s["targets"]["chamfer_met"] = c <= 0.03;
  }
  if (paired > 0) {
    const double speedup = t_mlp / t_higs;
    const bool ok = speedup >= 20 && c_higs <= c_mlp;
    std::printf("  HIGS vs MLP over %d rooms: %.1fx faster, Chamfer %.2f vs %.2f cm (>= 20x, <=): %s\n",
                paired, speedup, 100 * c_higs / paired, 100 * c_mlp / paired, ok ? "met" : "MISSED");
    s["targets"]["mlp_paired_rooms"] = paired;
    s["targets"]["speedup_vs_mlp"] = speedup;
    s["targets"]["speedup_met"] = ok;
  }
  if (memory_pairs > 0) {
    std::printf("  HIGS memory / TSDF 2 cm, worst room: %.3f (<= 0.1): %s\n", worst_memory,
                worst_memory <= 0.1 ? "met" : "MISSED");
    s["targets"]["worst_memory_ratio_vs_tsdf_2cm"] = worst_memory;
    s["targets"]["memory_met"] = worst_memory <= 0.1;
  }
  if (vbg_pairs > 0) {
    const double t = vbg_map / vbg_pairs, me = vbg_mesh / vbg_pairs;
    std::printf("  HIGS / Open3D VoxelBlockGrid 2 cm over %d rooms: mapping time %.2fx (<= 2), meshing time %.2fx, "
                "memory %.3f worst room (<= 0.1): %s\n",
                vbg_pairs, t, me, vbg_memory, t <= 2 && vbg_memory <= 0.1 ? "met" : "MISSED");
    s["targets"]["vbg_rooms"] = vbg_pairs;
    s["targets"]["map_time_ratio_vs_vbg_2cm"] = t;
    s["targets"]["mesh_time_ratio_vs_vbg_2cm"] = me;
    s["targets"]["worst_memory_ratio_vs_vbg_2cm"] = vbg_memory;
    s["targets"]["vbg_met"] = t <= 2 && vbg_memory <= 0.1;
  }
  std::fflush(stdout);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_mapping: HIGS vs an iSDF-style MLP vs TSDF fusion");
  Options o;
  app.add_option("--seeds", o.seeds, "held-out synthetic room seeds (none: --seeds \"\")")->capture_default_str();
  app.add_option("--frames", o.frames, "frames per synthetic room")->capture_default_str();
  app.add_option("--width", o.width, "synthetic frame width")->capture_default_str();
  app.add_option("--height", o.height, "synthetic frame height")->capture_default_str();
  app.add_option("--replica", o.replica, "Replica scene folder, 'auto' ($HIGS_DATA_DIR or ../shared/data) or 'none'")
      ->capture_default_str();
  app.add_option("--methods", o.methods, "subset of: higs mlp tsdf")->capture_default_str();
  app.add_option("--higs-epochs", o.higs_epochs, "HIGS mapping epochs")->capture_default_str();
  app.add_option("--mlp-epochs", o.mlp_epochs, "MLP baseline epochs")->capture_default_str();
  app.add_option("--tsdf-voxels", o.tsdf_voxels, "TSDF voxel sizes (m)")->capture_default_str();
  app.add_option("--mesh-voxel", o.mesh_voxel_m, "marching-cubes lattice for HIGS and MLP (m)")->capture_default_str();
  app.add_option("--decoder", o.decoder, "SDF decoder weights (default: weights/sdf_decoder.pt)");
  app.add_option("--init", o.init, "HIGS initialisation: full, no-e or no-ed")
      ->capture_default_str()
      ->check(CLI::IsMember({"full", "no-e", "no-ed"}));
  app.add_option("--encoders", o.encoder_dir, "folder of sdf_encoder_l<k>.pt (default: weights/)");
  higs::bench::add_bench_options(app, o.bench);  // --json: written after every row
  app.add_option("--save", o.save_dir, "write meshes, renders and SDF slices here");
  app.add_option("--open3d", o.open3d, "Open3D TSDF cross-check rows: auto (when python3-open3d is installed) or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "none"}));
  return higs::bench::run_bench(app, o.bench, argc, argv, [&] {
    if (o.decoder.empty()) o.decoder = higs::cli::default_weights_path("sdf_decoder.pt");
    std::vector<Row> rows;
    higs::Json summary;
    const auto write_json = [&] {
      if (o.bench.json_file.empty()) return;
      higs::Json j = {{"threads", torch::get_num_threads()}, {"frames", o.frames},
                      {"higs_epochs", o.higs_epochs},        {"mlp_epochs", o.mlp_epochs}, {"init", o.init},
                      {"decoder", higs::cli::recorded_path(o.decoder)},                {"rows", higs::Json::array()}};
      for (const auto& r : rows) j["rows"].push_back(r.to_json());
      if (!summary.is_null()) j["summary"] = summary;
      higs::bench::write_json(o.bench.json_file, j);
    };
    std::printf("%-16s %-16s %9s %8s %9s %8s %10s\n", "scene", "method", "map_s", "mesh_s",
                "chamf_cm", "F@5cm%", "memory_MB");
    // Frames, rays and the evaluation region once per scene; then HIGS and
    // TSDF on every scene, then the (much slower) MLP scene by scene, so a
    // run cut short still holds the complete HIGS and TSDF columns.
    std::vector<Scene> scenes = open_scenes(o);
    std::vector<std::vector<higs::Frame>> frames(scenes.size());
    std::vector<higs::RayBank> banks;
    std::vector<torch::Tensor> regions;
    higs::LocalMappingConfig hc;
    hc.epochs = o.higs_epochs;
    hc.initialisation = o.init;
    std::vector<higs::SdfEncoder> encoders;
    if (o.init == "full" && wants(o, "higs")) {
      encoders = higs::load_sdf_encoders(higs::cli::sdf_encoder_dir_or_shipped(o.encoder_dir, hc.grid.levels.size()),
                                          hc.grid.levels.size());
    }
    for (size_t k = 0; k < scenes.size(); ++k) {
      const higs::Dataset& ds = *scenes[k].dataset;
      for (int64_t i = 0; i < ds.size(); ++i) frames[k].push_back(ds.frame(i));
      banks.push_back(higs::make_ray_bank(frames[k], hc.sampling));
      regions.push_back(banks.back().surface_points(300000, 1));  // evaluation region
    }
    for (int phase = 0; phase < 2; ++phase)
    for (size_t k = 0; k < scenes.size(); ++k) {
      const Scene& scene = scenes[k];
      const higs::Dataset& ds = *scene.dataset;
      if (!ds.ground_truth() || !ds.ground_truth()->mesh) {
        if (phase == 0) std::printf("%s: no ground-truth mesh, skipped\n", scene.name.c_str());
        continue;
      }
      const higs::TriangleMesh& gt = *ds.ground_truth()->mesh;
      const higs::RayBank& bank = banks[k];
      const torch::Tensor& observed = regions[k];
      higs::MarchingCubesConfig mc;
      mc.voxel_size_m = o.mesh_voxel_m;
      const auto finish = [&](Row r, const higs::TriangleMesh& mesh, const higs::PointFunction& sdf,
                              const higs::GridSpec& box) {
        r.scene = scene.name;
        r.synthetic = scene.synthetic;
        r.metrics = higs::evaluate_mesh_observed(mesh, gt, {}, observed);
        r.extra["faces"] = mesh.num_faces();
        save_outputs(o, r, mesh, sdf, box);
        print_row(r);
        rows.push_back(r);
        write_json();
      };

      if (phase == 0 && wants(o, "higs")) {
        Row r;
        r.method = "higs";
        const higs::LocalMappingResult m = higs::map_local(bank, higs::load_sdf_decoder(o.decoder), hc, encoders);
        r.map_s = m.timings.total_s;
        const higs::SdfMap map = higs::SdfMap::single(m.field, m.observed);
        auto t0 = Clock::now();
        const higs::TriangleMesh mesh = higs::extract_sdf_map_mesh(map, mc);
        r.mesh_s = seconds_since(t0);
        higs::SdfField field = m.field;
        r.memory_bytes = double(field->memory_bytes());  // features, sparse-level index, decoder
        r.extra = {{"final_loss", m.epoch_loss.empty() ? 0.0 : m.epoch_loss.back()},
                   {"timings_s", m.timings.to_json()}, {"epochs", o.higs_epochs}};
        finish(r, mesh, [field](const torch::Tensor& p) mutable { return field->sdf_no_grad(p); },
               field->grid()->spec());
      }
      for (double voxel : phase == 0 && wants(o, "tsdf") ? o.tsdf_voxels : std::vector<double>{}) {
        Row r;
        char name[32];
        std::snprintf(name, sizeof(name), "tsdf_%gcm", voxel * 100);
        r.method = name;
        higs::TsdfFusionConfig tc;
        tc.voxel_size_m = voxel;
        auto t0 = Clock::now();
        const higs::TsdfVolume vol = higs::fuse_frames(frames[k], tc);
        r.map_s = seconds_since(t0);
        t0 = Clock::now();
        const higs::TriangleMesh mesh = vol.extract_mesh();
        r.mesh_s = seconds_since(t0);
        // Memory as block-sparse TSDFs store it (8^3 blocks holding data);
        // the dense box this baseline allocates is kept beside it.
        const int64_t blocks = vol.allocated_blocks();
        r.memory_bytes = double(higs::TsdfVolume::block_sparse_bytes(blocks));
        r.extra = {{"blocks", blocks}, {"dense_memory_bytes", vol.memory_bytes()},
                   {"truncation_m", tc.truncation_m()}};
        finish(r, mesh, {}, {});
        if (o.open3d == "auto") {
          std::string dir = o.save_dir.empty() ? (std::filesystem::temp_directory_path() /
                                                  ("higs_bench_mapping_" + std::to_string(::getpid())))
                                                     .string()
                                               : o.save_dir;
          dir += "/open3d_" + scene.name;
          for (char& ch : dir) ch = ch == ':' ? '_' : ch;
          const higs::bench::Open3dTsdf o3d =
              higs::bench::run_open3d_tsdf(ds, voxel, tc.truncation_m(), tc.max_depth_m, dir);
          if (!o3d.available) {
            std::printf("%-16s open3d skipped: %s\n", scene.name.c_str(), o3d.skipped.c_str());
            continue;
          }
          // Both of Open3D's pipelines; memory is the VoxelBlockGrid's
          // allocated blocks for both (the scalable volume allocates the same
          // 8^3-voxel blocks, with colour fields besides).
          const auto open3d_row = [&](const std::string& pipeline, double fusion_s, double mesh_s,
                                      const char* fusion, const higs::TriangleMesh& o3d_mesh) {
            Row ro;
            ro.method = "open3d_" + pipeline + "_" + std::string(name + 5);
            ro.map_s = fusion_s;
            ro.mesh_s = mesh_s;
            ro.memory_bytes = double(o3d.block_memory_bytes);
            ro.extra = {{"blocks", o3d.blocks}, {"fusion", fusion}, {"script_runs", o3d.attempts},
                        {"memory", "VoxelBlockGrid 8^3 blocks x (tsdf + weight float32)"}};
            finish(ro, o3d_mesh, {}, {});
          };
          open3d_row("scalable", o3d.scalable_fusion_s, o3d.scalable_mesh_s, "ScalableTSDFVolume", o3d.mesh);
          if (o3d.vbg_meshed) {
            open3d_row("vbg", o3d.vbg_fusion_s, o3d.vbg_mesh_s, "t.geometry.VoxelBlockGrid, 8^3 blocks",
                       o3d.vbg_mesh);
          } else {
            std::printf("%-16s open3d_vbg skipped: Open3D aborted in VoxelBlockGrid::extract_triangle_mesh (%d runs)\n",
                        scene.name.c_str(), o3d.attempts);
          }
        }
      }
      if (phase == 1 && wants(o, "mlp")) {
        Row r;
        r.method = "mlp";
        higs::MlpMappingConfig c;
        c.epochs = o.mlp_epochs;
        const higs::MlpMappingResult m = higs::map_mlp(bank, c);
        r.map_s = m.timings.total_s;
        const higs::PointFunction sdf = [&m](const torch::Tensor& p) { return m.sdf_no_grad(p); };
        auto t0 = Clock::now();
        const higs::TriangleMesh mesh = higs::extract_field_mesh(sdf, m.bounds, m.observed, mc);
        r.mesh_s = seconds_since(t0);
        r.memory_bytes = double(m.parameter_bytes());
        r.extra = {{"final_loss", m.epoch_loss.empty() ? 0.0 : m.epoch_loss.back()},
                   {"timings_s", m.timings.to_json()}, {"epochs", o.mlp_epochs}};
        finish(r, mesh, sdf, m.bounds);
      }
    }
    summary = summarise(rows);
    write_json();
    return 0;
  });
}
