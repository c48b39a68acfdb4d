// Training-free grounding (Sec. 3.3.2, Table 2 rows 1-2 of the paper) on
// held-out synthetic rooms, with the same query points and the same grouping
// for both inputs, measured in the same run:
//   raw:  the lifted points voxel-downsampled at 5 cm with mean-pooled 768-d
//         features (the way Locate-3D prepares its input; no grid),
//   ours: the same points with features decoded from the map's VL field.
// Queries per room: "the {category}" for every object whose category is
// unique in the room (category), "the {colour} {category}" for objects whose
// category repeats but whose colour + category does not (category + colour),
// and the generator's referring expressions (spatial; also grounded with
// their relation measured on the boxes, "spatial, relational", as ground
// --method relational does; "all" leaves those out). Top-1 box IoU with the
// ground-truth box >= 0.25 / 0.5 gives Acc@25 / Acc@50. Memory: raw =
// points x (3 + 768) float32; ours = SDF + VL grids (features and index
// tensors) + the query points (3 float32 each); "ours, compact" decodes the
// map written with compact storage and read back (map_file.h), its memory
// the whole compact file + the query points. Each room is also mapped
// SDF-only (--semantics off) on the same frames, so the cost of the joint
// VL mapping is measured in the same run.
#include <ATen/CPUGeneratorImpl.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/map/map_file.h"
#include "core/base/unit_rows.h"
#include "core/data/synth_dataset.h"
#include "models/grounding/free_grounding.h"
#include "models/grounding/grounding_tally.h"
#include "models/grounding/relational_grounding.h"
#include "slam/mapping/sdf_map_run.h"
#include "slam/semantics/feature_lifting.h"
#include "slam/semantics/vl_encoder_init.h"

namespace {

struct Query {
  std::string text, type;
  int target = -1;
};

// Mean score of the query points inside an object's box (-2 when none is).
double mean_score_in_box(const torch::Tensor& points, const torch::Tensor& scores, const higs::ObjectBox& o) {
  const torch::Tensor lo = torch::tensor({o.min.x(), o.min.y(), o.min.z()}, torch::kFloat32);
  const torch::Tensor hi = torch::tensor({o.max.x(), o.max.y(), o.max.z()}, torch::kFloat32);
  const torch::Tensor inside = (points.ge(lo) & points.le(hi)).all(1);
  return inside.any().item<bool>() ? scores.index({inside}).mean().item<double>() : -2.0;
}

std::vector<Query> room_queries(const higs::SynthDataset& ds) {
  std::map<std::string, int> per_cat, per_cat_col;
  const auto& objects = ds.ground_truth()->objects;
  for (const auto& o : objects) ++per_cat[o.category], ++per_cat_col[o.color + "|" + o.category];
  std::vector<Query> q;
  auto spaced = [](std::string s) {
    for (auto& ch : s) ch = ch == '_' ? ' ' : ch;
    return s;
  };
  for (const auto& o : objects) {
    if (per_cat[o.category] == 1) {
      q.push_back({"the " + spaced(o.category), "category", o.instance_id});
    } else if (!o.color.empty() && per_cat_col[o.color + "|" + o.category] == 1) {
      q.push_back({"the " + o.color + " " + spaced(o.category), "category+colour", o.instance_id});
    }
  }
  for (const auto& u : ds.utterances().utterances) q.push_back({u.text, "spatial", u.target_id});
  return q;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_grounding_free: training-free grounding, raw lifted cloud vs our grids");
  std::vector<uint64_t> seeds{0, 1, 2, 3, 4};
  int64_t frames = 100;
  int epochs = 20;
  double voxel_m = 0.05;
  int64_t vl_points_per_frame = higs::VlMappingConfig{}.points_per_frame;
  std::string init = "full";
  double vl_fine_voxel_m = higs::VlMappingConfig{}.levels.back().voxel_size_m;
  higs::bench::BenchOptions bo;
  app.add_option("--seeds", seeds, "held-out synthetic room seeds")->capture_default_str();
  app.add_option("--frames", frames, "frames per room")->capture_default_str();
  app.add_option("--epochs", epochs, "mapping epochs")->capture_default_str();
  app.add_option("--voxel", voxel_m, "downsampling of the raw cloud and the query points (m)")->capture_default_str();
  app.add_option("--vl-points-per-frame", vl_points_per_frame, "lifted points per frame and mapping step (map.mapping.vl.points_per_frame)")
      ->capture_default_str();
  app.add_option("--vl-fine-voxel", vl_fine_voxel_m, "voxel of the VL grid's fine level (map.mapping.vl.levels)")
      ->capture_default_str();
  app.add_option("--init", init, "initialisation of the joint maps: full, no-e or no-ed (no-ed trains both decoders with each map)")
      ->check(CLI::IsMember({"full", "no-e", "no-ed"}))
      ->capture_default_str();
  higs::bench::add_bench_options(app, bo);
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
    using namespace higs;
    const SdfDecoder decoder = load_sdf_decoder(cli::default_weights_path("sdf_decoder.pt"));
    const VlDecoder vl_decoder = load_vl_decoder(cli::default_weights_path("vl_decoder.pt"));
    SdfMapRunConfig mc;
    mc.mapping.epochs = epochs;
    mc.mapping.vl.semantics = "on";
    mc.mapping.vl.points_per_frame = vl_points_per_frame;
    mc.mapping.initialisation = init;
    mc.mapping.vl.levels.back().voxel_size_m = vl_fine_voxel_m;
    mc.validate("bench_grounding_free");
    const auto encoders = load_sdf_encoders(cli::sdf_encoder_dir_or_shipped("", 2), 2);
    const auto vl_encoders =
        load_vl_encoders(std::filesystem::path(cli::default_weights_path("vl_decoder.pt")).parent_path().string(), 2);
    const synth::SemanticTable table;
    const FreeGroundingConfig gc;
    const TextEmbedder embed = [&](const std::string& phrase) { return table.text_embedding(phrase); };
    std::map<std::string, std::map<std::string, higs::GroundingTally>> tally;  // input -> type -> tally
    double raw_mb = 0, ours_mb = 0, compact_mb = 0, joint_s = 0, sdf_only_s = 0;
    Json rooms = Json::array();
    const std::string compact_path =
        (std::filesystem::temp_directory_path() / ("higs_bench_free_" + std::to_string(::getpid()) + ".higs")).string();
    for (uint64_t seed : seeds) {
      SynthDatasetConfig sc;
      sc.seed = seed;
      sc.frames = frames;
      const SynthDataset ds(sc);
      // Raw cloud: up to 1500 pixels with depth per mask and frame (dense at
      // 5 cm), pooled at voxel_m per frame, then across frames (a mean of
      // per-frame means, so one frame's full-resolution cloud at most is in memory).
      FeatureLiftingConfig all = mc.mapping.vl.lifting;
      all.points_per_mask = 1500;
      auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
      std::vector<torch::Tensor> pts, feats;
      for (int64_t i = 0; i < ds.size(); ++i) {
        const Frame f = ds.frame(i);
        const LiftedFeatures l = lift_frame_features(f, f.T_world_sensor, all, gen);
        pts.push_back(l.points);
        feats.push_back(l.features.index_select(0, l.feature_row));
        auto [p, q] = voxel_downsample_features(pts.back(), feats.back(), voxel_m);
        pts.back() = p;
        feats.back() = q;
      }
      auto [raw_points, raw_features] = voxel_downsample_features(torch::cat(pts), torch::cat(feats), voxel_m);
      // Ours: map the room (SDF + VL), decode at the same points.
      SdfMapRunResult r = run_sdf_mapping(ds, decoder, mc, encoders, vl_decoder, vl_encoders);
      const double map_s = r.mapping.timings.total_s;
      SdfMapRunConfig sdf_only = mc;
      sdf_only.mapping.vl.semantics = "off";
      const double sdf_s = run_sdf_mapping(ds, decoder, sdf_only, encoders).mapping.timings.total_s;
      joint_s += map_s;
      sdf_only_s += sdf_s;
      VlField vl(r.mapping.vl_grid, r.mapping.vl_decoder);
      // Points in unallocated VL cells know nothing: zero features (score 0).
      const auto our_features =
          vl->features_no_grad(raw_points) * vl->observed(raw_points).unsqueeze(1).to(torch::kFloat32);
      save_sdf_map(compact_path, r.map, MapStorage::compact);
      const SdfMap compact_map = load_sdf_map(compact_path, r.mapping.field->decoder());  // no-ed: the map's own
      VlField compact_vl(compact_map.submaps[0].vl, r.mapping.vl_decoder);
      const auto compact_features = compact_vl->features_no_grad(raw_points) *
                                    compact_vl->observed(raw_points).unsqueeze(1).to(torch::kFloat32);
      const double raw_bytes = double(raw_points.size(0)) * double(3 + raw_features.size(1)) * 4;
      const double query_bytes = double(raw_points.size(0) * 3 * 4);
      const double our_bytes = double(r.map.grid_bytes() + r.map.vl_grid_bytes()) + query_bytes;
      const double compact_bytes = double(std::filesystem::file_size(compact_path)) + query_bytes;
      std::filesystem::remove(compact_path);
      raw_mb += raw_bytes / 1e6;
      ours_mb += our_bytes / 1e6;
      compact_mb += compact_bytes / 1e6;
      std::map<int, const ObjectBox*> boxes;
      for (const auto& o : ds.ground_truth()->objects) boxes[o.instance_id] = &o;
      const auto queries = room_queries(ds);
      // Unit features once per input; one matrix-vector product per query.
      const torch::Tensor raw_unit = unit_rows(raw_features), our_unit = unit_rows(our_features),
                          compact_unit = unit_rows(compact_features);
      std::map<std::string, std::map<std::string, higs::GroundingTally>> room_tally;
      Json per_query = Json::array();
      for (const auto& q : queries) {
        Json record = {{"text", q.text}, {"type", q.type}, {"target", q.target}};
        const torch::Tensor text = table.text_embedding(q.text);
        const ObjectBox& gt = *boxes.at(q.target);
        for (const auto& [input, f] : {std::pair<std::string, torch::Tensor>{"raw", raw_unit},
                                       {"ours", our_unit},
                                       {"ours, compact", compact_unit}}) {
          const torch::Tensor scores = f.matmul(text / text.norm());
          const FreeGroundingResult g = ground_scored(raw_points, scores, gc);
          if (q.type == "category+colour") {
            // How far the target's mean score stands above the best other
            // object of its category (a colour the field must tell apart).
            double best_other = -2;
            for (const auto& o : ds.ground_truth()->objects) {
              if (o.instance_id != gt.instance_id && o.category == gt.category) {
                best_other = std::max(best_other, mean_score_in_box(raw_points, scores, o));
              }
            }
            record[input + "_colour_margin"] = mean_score_in_box(raw_points, scores, gt) - best_other;
          }
          const double iou = g.boxes.empty() ? 0.0 : box_iou(g.boxes[0].min, g.boxes[0].max, gt.min, gt.max);
          tally[input][q.type].add(iou);
          tally[input]["all"].add(iou);
          room_tally[input][q.type].add(iou);
          record[input + "_iou"] = iou;
          if (q.type == "spatial") {
            // The same query with its relation measured on the boxes
            // (ground --method relational), on the same points.
            const RelationalGroundingResult rg = ground_relational(raw_points, f, q.text, embed, gc, {});
            const double riou =
                rg.boxes.empty() ? 0.0 : box_iou(rg.boxes[0].min, rg.boxes[0].max, gt.min, gt.max);
            tally[input]["spatial, relational"].add(riou);
            room_tally[input]["spatial, relational"].add(riou);
            record[input + "_relational_iou"] = riou;
          }
        }
        per_query.push_back(record);
      }
      Json rt;
      for (const auto& [input, types] : room_tally)
        for (const auto& [type, t] : types) rt[input][type] = t.to_json();
      rooms.push_back({{"seed", seed},
                       {"query_points", raw_points.size(0)},
                       {"raw_mb", raw_bytes / 1e6},
                       {"ours_mb", our_bytes / 1e6},
                       {"ours_compact_mb", compact_bytes / 1e6},
                       {"joint_mapping_s", map_s},
                       {"sdf_only_mapping_s", sdf_s},
                       {"vl_mean_cos_sim", r.metrics["vl"]["mean_cos_sim"]},
                       {"results", rt},
                       {"queries", per_query}});
      std::printf("room %llu: %lld query points, raw %.1f MB, ours %.2f MB, %zu queries, mapping %.1f s "
                  "(SDF only %.1f s), VL cos-sim %.3f\n",
                  static_cast<unsigned long long>(seed), static_cast<long long>(raw_points.size(0)), raw_bytes / 1e6,
                  our_bytes / 1e6, queries.size(), map_s, sdf_s,
                  r.metrics["vl"]["mean_cos_sim"].is_number() ? r.metrics["vl"]["mean_cos_sim"].get<double>() : 0.0);
      std::fflush(stdout);
    }
    const double nr = double(seeds.size());
    std::printf("\n%-13s %-19s %6s %8s %8s %10s\n", "input", "queries", "n", "Acc@25", "Acc@50", "MB/room");
    Json results;
    const std::map<std::string, double> input_mb = {{"raw", raw_mb}, {"ours", ours_mb}, {"ours, compact", compact_mb}};
    for (const char* input : {"raw", "ours", "ours, compact"}) {
      for (const char* type : {"category", "category+colour", "spatial", "all", "spatial, relational"}) {
        const higs::GroundingTally& t = tally[input][type];
        std::printf("%-13s %-19s %6d %8.3f %8.3f %10.2f\n", input, type, t.n, t.acc25(), t.acc50(),
                    input_mb.at(input) / nr);
        results[input][type] = t.to_json();
      }
    }
    std::printf("memory ratio ours / raw: 1/%.1f; compact file / raw: 1/%.1f\n", raw_mb / ours_mb,
                raw_mb / compact_mb);
    std::printf("mapping time per room: joint SDF + VL %.1f s, SDF only %.1f s (ratio %.2f)\n", joint_s / nr,
                sdf_only_s / nr, joint_s / sdf_only_s);
    if (!bo.json_file.empty()) {
      bench::write_json(bo.json_file, {{"bench", "bench_grounding_free"},
                                       {"seeds", seeds},
                                       {"frames", frames},
                                       {"epochs", epochs},
                                       {"voxel_m", voxel_m},
                                       {"vl_points_per_frame", vl_points_per_frame},
                                       {"init", init},
                                       {"vl_fine_voxel_m", vl_fine_voxel_m},
                                       {"grounding", gc.to_json()},
                                       {"results", results},
                                       {"raw_mb_per_room", raw_mb / nr},
                                       {"ours_mb_per_room", ours_mb / nr},
                                       {"ours_compact_mb_per_room", compact_mb / nr},
                                       {"joint_mapping_s_per_room", joint_s / nr},
                                       {"sdf_only_mapping_s_per_room", sdf_only_s / nr},
                                       {"rooms", rooms}});
    }
    return 0;
  });
}
