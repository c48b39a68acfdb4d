// Learned initialisation (Sec. 4.2, Table 7 of the paper): F-score and time
// of the three mapping variants after 0, 1, 2, 5, 10, 20 and 100 epochs, on the
// same frames in the same run:
//   full  = pre-trained decoder + encoders (Algorithm 1),
//   no-e  = pre-trained decoder, random features,
//   no-ed = random features and a decoder trained from scratch with them.
// Scenes: held-out synthetic rooms (ground-truth mesh) and, when
// ../shared/data is present, 7-Scenes redkitchen, scored for self-consistency
// against a 1 cm TSDF fused from the same frames. Writes a table, a JSON file
// (after every scene) and a PNG plot of the mean F-score over the synthetic
// rooms against epochs, one line per variant.
#include <ATen/CPUGeneratorImpl.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/data/open_dataset.h"
#include "core/data/synth_dataset.h"
#include "core/base/file_util.h"
#include "core/viz/line_plot.h"
#include "core/mesh/mesh_metrics.h"
#include "core/base/runtime.h"
#include "core/base/clock.h"
#include "models/decoders/sdf_decoder.h"
#include "models/encoders/sdf_encoder.h"
#include "slam/mapping/grid_builder.h"
#include "slam/mapping/local_mapper.h"
#include "slam/sdf/observed_grid.h"
#include "models/fields/sdf_map_mesh.h"
#include "slam/baselines/tsdf_fusion.h"

namespace {

using higs::bench::Clock;
using higs::bench::seconds_since;

struct Scene {
  std::string name;
  bool synthetic = true;
  std::vector<higs::Frame> frames;
  higs::TriangleMesh reference;  // GT mesh, or the 1 cm TSDF for real data
};

struct Point {
  std::string scene, variant;
  bool synthetic = true;
  int epochs = 0;
  double time_s = 0;
  higs::ReconstructionMetrics metrics;
};

std::vector<Scene> load_scenes(const std::vector<uint64_t>& seeds, int64_t frames, const std::string& kitchen) {
  std::vector<Scene> scenes;
  for (uint64_t seed : seeds) {
    higs::SynthDatasetConfig sc;
    sc.seed = seed;
    sc.frames = frames;
    sc.features = false;
    sc.utterances = false;
    const higs::SynthDataset ds(sc);
    Scene s{"synth:" + std::to_string(seed), true, {}, *ds.ground_truth()->mesh};
    for (int64_t i = 0; i < ds.size(); ++i) s.frames.push_back(ds.frame(i));
    scenes.push_back(std::move(s));
  }
  if (!kitchen.empty()) {
    const auto ds = higs::open_dataset("7scenes:" + kitchen);
    Scene s{"7scenes-redkitchen", false, {}, {}};
    for (int64_t i = 0; i < ds->size(); ++i) s.frames.push_back(ds->frame(i));
    higs::TsdfFusionConfig tc;
    tc.voxel_size_m = 0.01;
    s.reference = higs::fuse_frames(s.frames, tc).extract_mesh();
    scenes.push_back(std::move(s));
  }
  return scenes;
}


// Mean F-score per (variant, epochs) over the synthetic rooms, the plot and the targets.
higs::Json summarise(const std::vector<Point>& points, const std::string& plot_file) {
  std::map<std::string, std::map<int, std::vector<double>>> f, t;
  for (const auto& p : points) {
    if (!p.synthetic) continue;
    f[p.variant][p.epochs].push_back(p.metrics.fscore);
    t[p.variant][p.epochs].push_back(p.time_s);
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? std::nan("") : s / double(v.size());
  };
  higs::Json out = {{"means", higs::Json::object()}};
  std::vector<higs::PlotSeries> series;
  const std::map<std::string, cv::Scalar> colors{{"full", {60, 60, 210}}, {"no-e", {200, 120, 30}}, {"no-ed", {60, 160, 60}}};
  std::printf("\nmean over synthetic rooms\n%-8s %7s %9s %9s\n", "variant", "epochs", "time_s", "F@5cm%");
  for (const auto& [variant, by_epoch] : f) {
    higs::PlotSeries s;
    s.name = variant;
    s.color_bgr = colors.count(variant) ? colors.at(variant) : cv::Scalar(90, 90, 90);
    for (const auto& [e, v] : by_epoch) {
      const double fm = mean(v), tm = mean(t[variant][e]);
      std::printf("%-8s %7d %9.2f %9.1f\n", variant.c_str(), e, tm, 100 * fm);
      out["means"][variant][std::to_string(e)] = {{"fscore", fm}, {"time_s", tm}, {"rooms", v.size()}};
      s.x.push_back(e);
      s.y.push_back(100 * fm);
    }
    series.push_back(s);
  }
  if (!plot_file.empty() && !series.empty()) {
    higs::LinePlotConfig pc;
    pc.title = "SDF mapping: F-score@5cm vs epochs (mean of synthetic rooms)";
    pc.x_label = "epochs";
    pc.y_label = "F-score %";
    pc.log1p_x = true;
    pc.y_min = 0;
    pc.y_max = 100;
    higs::write_line_plot_png(plot_file, series, pc);
  }
  const auto at = [&](const std::string& v, int e) {
    return f.count(v) && f[v].count(e) ? mean(f[v][e]) : std::nan("");
  };
  const double full0 = at("full", 0), full10 = at("full", 10), full100 = at("full", 100), noe10 = at("no-e", 10);
  std::printf("\ntargets (synthetic rooms)\n");
  std::printf("  full after 0 epochs %.1f %% (>= 60): %s\n", 100 * full0, full0 >= 0.6 ? "met" : "MISSED");
  std::printf("  full at 10 %.1f vs no-e at 10 %.1f (>= +3 points): %s\n", 100 * full10, 100 * noe10,
              full10 >= noe10 + 0.03 ? "met" : "MISSED");
  std::printf("  full at 10 %.1f vs full at 100 %.1f (within 2 points): %s\n", 100 * full10, 100 * full100,
              full10 >= full100 - 0.02 ? "met" : "MISSED");
  out["targets"] = {{"full0_met", full0 >= 0.6}, {"full10_vs_noe10_met", full10 >= noe10 + 0.03},
                    {"full10_vs_full100_met", full10 >= full100 - 0.02}};
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_init: learned initialisation vs random features vs no pre-training");
  std::vector<uint64_t> seeds{0, 1, 2, 3, 4};
  std::vector<int> checkpoints{0, 1, 2, 5, 10, 20, 100};
  std::vector<std::string> variants{"full", "no-e", "no-ed"};
  int64_t frames_n = 100;
  higs::bench::BenchOptions bo;
  std::string kitchen = "auto", decoder_path, encoder_dir, plot_file = "out/bench_init.png";
  app.add_option("--seeds", seeds, "held-out synthetic room seeds")->capture_default_str();
  app.add_option("--frames", frames_n, "frames per synthetic room")->capture_default_str();
  app.add_option("--epochs", checkpoints, "epoch counts to score (the largest is run)")->capture_default_str();
  app.add_option("--variants", variants, "subset of: full no-e no-ed")->capture_default_str();
  app.add_option("--kitchen", kitchen, "7-Scenes redkitchen folder, 'auto' or 'none'")->capture_default_str();
  app.add_option("--decoder", decoder_path, "SDF decoder (default: weights/sdf_decoder.pt)");
  app.add_option("--encoders", encoder_dir, "folder of sdf_encoder_l<k>.pt (default: weights/)");
  higs::bench::add_bench_options(app, bo);  // --json: written after every scene
  app.add_option("--plot", plot_file, "F-score against epochs (PNG)")->capture_default_str();
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
    const std::string& json_file = bo.json_file;
    if (decoder_path.empty()) decoder_path = higs::cli::default_weights_path("sdf_decoder.pt");
    const int last = *std::max_element(checkpoints.begin(), checkpoints.end());
    const std::set<int> wanted(checkpoints.begin(), checkpoints.end());
    higs::LocalMappingConfig base;
    base.epochs = last;
    std::vector<higs::SdfEncoder> encoders;
    const bool full = std::find(variants.begin(), variants.end(), "full") != variants.end();
    const size_t levels = base.grid.levels.size();
    if (full) encoders = higs::load_sdf_encoders(higs::cli::sdf_encoder_dir_or_shipped(encoder_dir, levels), levels);
    std::vector<Point> points;
    const auto write_json = [&](const higs::Json& summary) {
      if (json_file.empty()) return;
      higs::Json j = {{"threads", torch::get_num_threads()}, {"decoder", higs::cli::recorded_path(decoder_path)},
                      {"frames", frames_n}, {"points", higs::Json::array()}};
      for (const auto& p : points) {
        j["points"].push_back({{"scene", p.scene}, {"variant", p.variant}, {"synthetic", p.synthetic},
                               {"epochs", p.epochs}, {"time_s", p.time_s}, {"metrics", p.metrics.to_json()}});
      }
      if (!summary.is_null()) j["summary"] = summary;
      higs::bench::write_json(json_file, j);
    };
    std::printf("%-20s %-8s %7s %9s %9s %9s\n", "scene", "variant", "epochs", "time_s", "chamf_cm", "F@5cm%");
    for (Scene& scene : load_scenes(seeds, frames_n, higs::bench::find_shared_data(kitchen, "7scenes-redkitchen"))) {
      const higs::RayBank bank = higs::make_ray_bank(scene.frames, base.sampling);
      const torch::Tensor region = bank.surface_points(300000, 1);
      // One observed grid for every variant and epoch count: the cells that
      // one pass over every frame's rays visits (what the mapper marks).
      const higs::GridSpec spec = higs::build_grid_spec(bank.surface_points(base.grid.max_points, base.seed), base.grid);
      higs::ObservedGridBuilder observed_builder(spec, spec.levels.back().voxel_size_m);
      {
        auto gen = at::make_generator<at::CPUGeneratorImpl>(base.seed + 11);
        observed_builder.add(higs::encoder_samples(bank, base, gen).points);
      }
      const higs::HierarchicalGrid observed = observed_builder.build();
      for (const std::string& variant : variants) {
        higs::LocalMappingConfig c = base;
        c.initialisation = variant;
        double hook_s = 0;
        const auto t_start = Clock::now();
        const higs::MappingEpochCallback on_epoch = [&](int done, const higs::SdfField& field) {
          if (!wanted.count(done) || (done == 0 && variant != "full")) return;
          const auto t0 = Clock::now();
          Point p{scene.name, variant, scene.synthetic, done, seconds_since(t_start) - hook_s, {}};
          higs::SdfField f = field;
          higs::MarchingCubesConfig mc;
          mc.voxel_size_m = 0.02;
          const higs::TriangleMesh mesh = higs::extract_field_mesh(
              [f](const torch::Tensor& x) mutable { return f->sdf_no_grad(x); }, spec, observed, mc);
          p.metrics = higs::evaluate_mesh_observed(mesh, scene.reference, {}, region);
          std::printf("%-20s %-8s %7d %9.2f %9.2f %9.1f\n", p.scene.c_str(), variant.c_str(), done, p.time_s,
                      100 * p.metrics.chamfer_l1_m, 100 * p.metrics.fscore);
          std::fflush(stdout);
          points.push_back(p);
          hook_s += seconds_since(t0);
        };
        higs::map_local(bank, higs::load_sdf_decoder(decoder_path), c, encoders, on_epoch);
      }
      write_json({});
    }
    write_json(summarise(points, plot_file));
    return 0;
  });
}
