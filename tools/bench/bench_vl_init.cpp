// Learned VL initialisation (Sec. 3.2, Table 7 cos-sim columns of the paper):
// mean cosine similarity of the decoded VL field against held-out lifted
// features after 0, 1, 2, 5, 10, 20 and 100 epochs of joint SDF + VL mapping,
// for the three variants on the same frames in the same run:
//   full  = pre-trained decoders + encoders (SDF and VL),
//   no-e  = pre-trained decoders, random features,
//   no-ed = random features and decoders trained from scratch with them.
// Rooms: held-out synthetic rooms (no network saw them in training).
#include <ATen/CPUGeneratorImpl.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/data/synth_dataset.h"
#include "core/grid/grid_query.h"
#include "slam/mapping/local_mapper.h"
#include "slam/semantics/vl_encoder_init.h"
#include "slam/semantics/vl_loss.h"

int main(int argc, char** argv) {
  CLI::App app("bench_vl_init: VL field cosine similarity against epochs, full vs no-e vs no-ed");
  std::vector<uint64_t> seeds{0, 1, 2};
  std::vector<int> checkpoints{0, 1, 2, 5, 10, 20, 100};
  std::vector<std::string> variants{"full", "no-e", "no-ed"};
  int64_t frames = 50;
  higs::bench::BenchOptions bo;
  app.add_option("--seeds", seeds, "held-out synthetic room seeds")->capture_default_str();
  app.add_option("--frames", frames, "frames per room")->capture_default_str();
  app.add_option("--epochs", checkpoints, "epoch counts to score (the largest is run)")->capture_default_str();
  app.add_option("--variants", variants, "subset of: full no-e no-ed")->capture_default_str();
  higs::bench::add_bench_options(app, bo);
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
    using namespace higs;
    const std::string weights = std::filesystem::path(cli::default_weights_path("vl_decoder.pt")).parent_path().string();
    const auto sdf_encoders = load_sdf_encoders(cli::sdf_encoder_dir_or_shipped("", 2), 2);
    const auto vl_encoders = load_vl_encoders(weights, 2);
    if (std::find(checkpoints.begin(), checkpoints.end(), 0) == checkpoints.end()) checkpoints.insert(checkpoints.begin(), 0);
    std::sort(checkpoints.begin(), checkpoints.end());
    const int max_epochs = checkpoints.back();
    const std::set<int> at(checkpoints.begin(), checkpoints.end());
    std::map<std::string, std::map<int, std::vector<double>>> cos;  // variant -> epoch -> per room
    std::map<std::string, std::vector<double>> time_s;
    for (uint64_t seed : seeds) {
      SynthDatasetConfig sc;
      sc.seed = seed;
      sc.frames = frames;
      sc.utterances = false;
      const SynthDataset ds(sc);
      LocalMappingConfig c;
      c.epochs = max_epochs;
      RayBank bank(c.sampling.min_depth_m, c.sampling.max_depth_m);
      FeatureBank features(c.vl.holdout_fraction, c.seed + 11);
      auto gen = at::make_generator<at::CPUGeneratorImpl>(c.seed + 13);
      for (int64_t i = 0; i < ds.size(); ++i) {
        const Frame f = ds.frame(i);
        bank.add_frame(f);
        features.add_frame(lift_frame_features(f, f.T_world_sensor, c.vl.lifting, gen));
      }
      for (const auto& v : variants) {
        c.initialisation = v;
        VlMappingInput in{&features, load_vl_decoder(weights + "/vl_decoder.pt"), vl_encoders, {}};
        in.on_epoch = [&](int done, const HierarchicalGrid& g, VlDecoder& d) {
          if (!at.count(done)) return;
          torch::NoGradGuard no_grad;
          const auto pred = d->forward(g->query(features.held_out_points()));
          cos[v][done].push_back(cosine_similarity_rows(pred, features.held_out_targets()).mean().item<double>());
        };
        const auto t0 = bench::Clock::now();
        map_local(bank, load_sdf_decoder(cli::default_weights_path("sdf_decoder.pt")), c,
                  v == "full" ? sdf_encoders : std::vector<SdfEncoder>{}, {}, in);
        time_s[v].push_back(bench::seconds_since(t0));
        std::printf("room %llu %-6s: cos %.3f after 0, %.3f after %d epochs (%.1f s)\n",
                    static_cast<unsigned long long>(seed), v.c_str(), cos[v][0].back(), cos[v][max_epochs].back(),
                    max_epochs, time_s[v].back());
        std::fflush(stdout);
      }
    }
    auto mean = [](const std::vector<double>& x) {
      double s = 0;
      for (double v : x) s += v;
      return x.empty() ? 0.0 : s / double(x.size());
    };
    std::printf("\nmean cosine similarity at held-out lifted points (%zu rooms, %lld frames)\n", seeds.size(),
                static_cast<long long>(frames));
    std::printf("%-8s", "variant");
    for (int e : checkpoints) std::printf(" %7s", ("ep " + std::to_string(e)).c_str());
    std::printf(" %9s\n", "time (s)");
    Json table;
    for (const auto& v : variants) {
      std::printf("%-8s", v.c_str());
      for (int e : checkpoints) {
        std::printf(" %7.3f", mean(cos[v][e]));
        table[v]["cos_sim"][std::to_string(e)] = mean(cos[v][e]);
      }
      std::printf(" %9.1f\n", mean(time_s[v]));
      table[v]["time_s"] = mean(time_s[v]);
      table[v]["per_room_final"] = cos[v][max_epochs];
    }
    if (!bo.json_file.empty()) {
      bench::write_json(bo.json_file, {{"bench", "bench_vl_init"}, {"seeds", seeds}, {"frames", frames},
                                       {"epochs", checkpoints}, {"results", table}});
    }
    return 0;
  });
}
