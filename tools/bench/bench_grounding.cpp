// The SDF-guided grounding network on held-out synthetic rooms (Table 2 of
// the paper: "Ours w/ SDF features" vs "w/o SDF features"), with the
// training-free similarity grounding on the same maps in the same run, and
// the training-free relational grounding (ground --method relational).
// Rooms: the seeds of 0..99 (never trained on) and of the training range
// 3000..3119 whose referring split is "test" (training skips those;
// --split val takes the validation rooms, which training scores; --split
// heldout every room of 0..99 and the test rooms of 3000..3119), mapped
// with the training world settings (the grounding rooms' cache is shared
// with higs_train grounding). Top-1 box IoU with the target's ground-truth
// box >= 0.25 / 0.5 gives Acc@25 / Acc@50, overall and per relation.
// The "raw point cloud" row (the paper's Locate-3D on the raw cloud) runs
// the network trained on the rooms' raw lifted clouds voxelised at the fine
// voxel (higs_train grounding --input cloud) on the test rooms' clouds.
// Memory per room: with SDF = SDF + VL grids (features and index tensors);
// without SDF = VL grid; similarity = SDF + VL grids (the SDF gives the
// surface it queries) + its query points (5 cm mesh vertices, 3 float32
// each); raw cloud = its voxels x (3 + 768) float32; the ", compact" rows
// run on the maps written with compact storage and read back (8-bit
// features, occupancy bits; map_file.h), their memory the whole compact
// file (SDF, VL and observed grids). Time: ms per query on the threads given
// (scene encoding shared by a room's queries included).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "bench_util.h"
#include "cli/common/weights.h"
#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/unit_rows.h"
#include "core/map/map_file.h"
#include "core/synth/referring.h"
#include "core/synth/semantics.h"
#include "core/data/synth_dataset.h"
#include "models/grounding/anchor_front.h"
#include "models/grounding/free_grounding.h"
#include "models/grounding/relational_grounding.h"
#include "models/grounding/similarity_prior.h"
#include "models/grounding/surface_queries.h"
#include "slam/semantics/vl_encoder_init.h"
#include "train/grounding/grounding_training.h"

namespace {

// A target the map saw: at least kSeenPoints surface points inside its box
// grown by 5 cm. A target the trajectory never saw is lost to every method.
constexpr int64_t kSeenPoints = 10;

// Surface points inside a box grown by `margin` metres.
int64_t points_in_box(const torch::Tensor& points, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                      double margin) {
  const torch::Tensor l = torch::tensor({lo.x() - margin, lo.y() - margin, lo.z() - margin}, torch::kFloat32);
  const torch::Tensor h = torch::tensor({hi.x() + margin, hi.y() + margin, hi.z() + margin}, torch::kFloat32);
  return ((points >= l) & (points <= h)).all(1).sum().item<int64_t>();
}

// The map's surface that `ground`'s training-free methods read (mesh
// vertices at 5 cm inside the VL grid) and the VL field decoded there, once
// per room for both rows; `seconds` (meshing and decoding) enters each
// row's time per query, as every `ground` call does this work.
struct RoomSurface {
  torch::Tensor points, features;
  double seconds = 0;
};

std::vector<RoomSurface> room_surfaces(const std::vector<higs::GroundingRoom>& rooms, higs::VlDecoder decoder) {
  using namespace higs;
  torch::NoGradGuard no_grad;
  std::vector<RoomSurface> out;
  for (const auto& room : rooms) {
    const auto t0 = Clock::now();
    VlField vl(room.map.submaps[0].vl, decoder);
    vl->eval();
    RoomSurface s;
    s.points = vl_surface_points(room.map, vl, 0.05, "room " + std::to_string(room.seed));
    s.features = vl->features_no_grad(s.points);
    s.seconds = seconds_since(t0);
    out.push_back(std::move(s));
  }
  return out;
}

// The rooms' maps passed through compact storage (map_file.h's
// MapStorage::compact): each written as a .higs file and read back, the way
// a compact map reaches its user, and made the rooms' network input again.
// File MB per room in both storages; how far the fields moved at the rooms'
// surface points: |SDF change| (mean, max) and the cosine of the decoded VL
// features to the exact map's (mean, minimum).
struct CompactRooms {
  std::vector<higs::GroundingRoom> rooms;
  double exact_file_mb = 0, compact_file_mb = 0;
  double sdf_mean_abs_m = 0, sdf_max_abs_m = 0, vl_mean_cos = 0, vl_min_cos = 1;
  higs::Json to_json() const {
    return {{"exact_file_mb_per_room", exact_file_mb}, {"compact_file_mb_per_room", compact_file_mb},
            {"sdf_mean_abs_change_m", sdf_mean_abs_m},  {"sdf_max_abs_change_m", sdf_max_abs_m},
            {"vl_mean_cos_to_exact", vl_mean_cos},      {"vl_min_cos_to_exact", vl_min_cos}};
  }
};

CompactRooms compact_rooms(const std::vector<higs::GroundingRoom>& rooms, const std::vector<RoomSurface>& surfaces,
                           const higs::RoomMappers& mappers) {
  using namespace higs;
  namespace fs = std::filesystem;
  torch::NoGradGuard no_grad;
  const fs::path dir = fs::temp_directory_path() / ("higs_bench_compact_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string exact_path = (dir / "exact.higs").string(), compact_path = (dir / "compact.higs").string();
  CompactRooms out;
  double sdf_sum = 0, cos_sum = 0;
  int64_t points = 0;
  const double nr = double(rooms.size());
  for (size_t r = 0; r < rooms.size(); ++r) {
    const GroundingRoom& room = rooms[r];
    save_sdf_map(exact_path, room.map);
    save_sdf_map(compact_path, room.map, MapStorage::compact);
    out.exact_file_mb += double(fs::file_size(exact_path)) / 1e6 / nr;
    out.compact_file_mb += double(fs::file_size(compact_path)) / 1e6 / nr;
    GroundingRoom c = room;
    set_grounding_room_map(c, load_sdf_map(compact_path, mappers.decoder),
                           "compact room " + std::to_string(room.seed));
    const torch::Tensor& p = surfaces[r].points;
    SdfField exact_field = room.map.submaps[0].field, compact_field = c.map.submaps[0].field;
    const torch::Tensor d = (compact_field->sdf_no_grad(p) - exact_field->sdf_no_grad(p)).abs();
    VlField vl(c.map.submaps[0].vl, mappers.vl_decoder);
    vl->eval();
    const torch::Tensor cos = torch::cosine_similarity(vl->features_no_grad(p), surfaces[r].features, 1);
    sdf_sum += d.sum().item<double>();
    cos_sum += cos.sum().item<double>();
    points += p.size(0);
    out.sdf_max_abs_m = std::max(out.sdf_max_abs_m, d.max().item<double>());
    out.vl_min_cos = std::min(out.vl_min_cos, cos.min().item<double>());
    out.rooms.push_back(std::move(c));
  }
  fs::remove_all(dir);
  out.sdf_mean_abs_m = points ? sdf_sum / double(points) : 0.0;
  out.vl_mean_cos = points ? cos_sum / double(points) : 0.0;
  return out;
}

// How often anchor_front (left / right in the relational method) finds the
// front of the rooms' oriented objects (the generator's oriented
// categories) from the surface points around their ground-truth boxes:
// within 45 degrees of the true facing, opposite (beyond 135), sideways, or
// no cue decided; per category.
struct FrontTally {
  int correct = 0, opposite = 0, sideways = 0, none = 0;
  int n() const { return correct + opposite + sideways + none; }
  higs::Json to_json() const {
    return {{"correct", correct}, {"opposite", opposite}, {"sideways", sideways}, {"none", none}};
  }
};

std::map<std::string, FrontTally> anchor_front_check(const std::vector<higs::GroundingRoom>& rooms,
                                                     const std::vector<RoomSurface>& surfaces,
                                                     const higs::TrainingRoomsConfig& world) {
  using namespace higs;
  std::map<std::string, FrontTally> out;
  for (size_t r = 0; r < rooms.size(); ++r) {
    const SynthDataset ds(world.room_config(rooms[r].seed, false));
    const auto& oriented = ds.config().referring.oriented_categories;
    for (const auto& o : ds.scene().objects) {
      if (std::find(oriented.begin(), oriented.end(), o.category) == oriented.end()) continue;
      const Eigen::Vector2d f = anchor_front(surfaces[r].points, BoxExtent{o.aabb_min, o.aabb_max, {0, 0}});
      FrontTally& t = out[o.category];
      FrontTally& all = out["all"];
      const double c = f.dot(Eigen::Vector2d(std::cos(o.yaw_rad), std::sin(o.yaw_rad)));
      int FrontTally::*slot = f.squaredNorm() == 0 ? &FrontTally::none
                              : c > std::cos(M_PI / 4) ? &FrontTally::correct
                              : c < -std::cos(M_PI / 4) ? &FrontTally::opposite
                                                        : &FrontTally::sideways;
      ++(t.*slot);
      ++(all.*slot);
    }
  }
  return out;
}

// Training-free grounding as `ground --method similarity` runs it on the
// rooms' surfaces, the default grouping. points_mb: the surface points'
// bytes per room (3 float32). boxes: every utterance's boxes (the
// similarity prior of the fused rows). seen: whether the map saw each
// utterance's target (kSeenPoints), in the order the evaluation records
// answers.
higs::GroundingEvaluation similarity_grounding(const std::vector<higs::GroundingRoom>& rooms,
                                               const std::vector<RoomSurface>& surfaces, double* points_mb,
                                               higs::PriorBoxes* boxes, std::vector<bool>* seen) {
  using namespace higs;
  torch::NoGradGuard no_grad;
  const synth::SemanticTable table;
  const FreeGroundingConfig gc;
  GroundingEvaluation out;
  double total_s = 0;
  *points_mb = 0;
  boxes->clear();
  seen->clear();
  for (size_t r = 0; r < rooms.size(); ++r) {
    const GroundingRoom& room = rooms[r];
    const torch::Tensor& points = surfaces[r].points;
    const auto t0 = Clock::now();
    boxes->emplace_back();
    *points_mb += double(points.numel() * 4) / 1e6 / double(rooms.size());
    for (size_t k = 0; k < room.utterances.size(); ++k) {
      const FreeGroundingResult g =
          ground_free(points, surfaces[r].features, table.text_embedding(room.utterances[k].text), gc);
      const Eigen::Vector3d none = Eigen::Vector3d::Zero();  // no box: IoU 0 with everything
      record_answer(out, room, k, g.boxes.empty() ? none : g.boxes[0].min, g.boxes.empty() ? none : g.boxes[0].max);
      boxes->back().push_back(g.boxes);
    }
    total_s += seconds_since(t0) + surfaces[r].seconds;
    for (const auto& u : room.utterances) {
      const ObjectBox& target = room.objects.at(u.target_id);
      seen->push_back(points_in_box(points, target.min, target.max, 0.05) >= kSeenPoints);
    }
  }
  out.ms_per_query = out.all.n ? 1000.0 * total_s / out.all.n : 0.0;
  return out;
}

// Relational grounding as `ground --method relational` runs it, on the same
// surface points: target, relation and anchors grounded on their own, the
// relation measured on the boxes. Where it loses: `candidates` tallies the
// best IoU of any candidate box with the target (the relation can only pick
// one that is there), `anchors` each anchor's box against its object.
struct RelationalDiagnostics {
  int applied = 0;  // utterances whose boxes the relation ordered
  higs::GroundingTally candidates, anchors;
  higs::Json to_json() const {
    return {{"relations_applied", applied},
            {"target_among_candidates", candidates.to_json()},
            {"anchors_found", anchors.to_json()}};
  }
};

higs::GroundingEvaluation relational_grounding(const std::vector<higs::GroundingRoom>& rooms,
                                               const std::vector<RoomSurface>& surfaces,
                                               const higs::FreeGroundingConfig& grouping,
                                               const higs::RelationalGroundingConfig& config,
                                               RelationalDiagnostics* diag) {
  using namespace higs;
  torch::NoGradGuard no_grad;
  const synth::SemanticTable table;
  const TextEmbedder embed = [&](const std::string& phrase) { return table.text_embedding(phrase); };
  GroundingEvaluation out;
  double total_s = 0;
  *diag = {};
  for (size_t r = 0; r < rooms.size(); ++r) {
    const GroundingRoom& room = rooms[r];
    const torch::Tensor& points = surfaces[r].points;
    const auto t0 = Clock::now();
    const torch::Tensor f = unit_rows(surfaces[r].features);  // once per room: its queries share it
    for (size_t k = 0; k < room.utterances.size(); ++k) {
      const RelationalGroundingResult g = ground_relational(points, f, room.utterances[k].text, embed, grouping, config);
      const Eigen::Vector3d none = Eigen::Vector3d::Zero();
      record_answer(out, room, k, g.boxes.empty() ? none : g.boxes[0].min, g.boxes.empty() ? none : g.boxes[0].max);
      const synth::Utterance& u = room.utterances[k];
      const ObjectBox& target = room.objects.at(u.target_id);
      double best = 0;
      for (const GroundedBox& b : g.boxes) best = std::max(best, box_iou(b.min, b.max, target.min, target.max));
      diag->candidates.add(best);
      if (!g.applied) continue;
      ++diag->applied;
      for (size_t a = 0; a < g.anchors.size() && a < u.anchor_ids.size(); ++a) {
        const ObjectBox& truth = room.objects.at(u.anchor_ids[a]);
        diag->anchors.add(box_iou(g.anchors[a].min, g.anchors[a].max, truth.min, truth.max));
      }
    }
    total_s += seconds_since(t0) + surfaces[r].seconds;
  }
  out.ms_per_query = out.all.n ? 1000.0 * total_s / out.all.n : 0.0;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("bench_grounding: the SDF-guided grounding network with and without SDF features, and "
               "training-free grounding, on held-out synthetic rooms");
  int rooms_wanted = 40;
  std::string model, model_no_sdf, model_cloud, cache_dir, split = "test";
  higs::bench::BenchOptions bo;
  app.add_option("--rooms", rooms_wanted,
                 "held-out room seeds (the first of 0..99, then 3000..3119, of --split; those without "
                 "referring expressions are skipped)")
      ->capture_default_str();
  app.add_option("--split", split,
                 "referring split of the rooms: test, val (held out from training's gradients, scored at its end), "
                 "or heldout (every room of 0..99, which no network trains on, then the test rooms of 3000..3119; "
                 "with --rooms 200 all of them)")
      ->check(CLI::IsMember({"test", "val", "heldout"}))
      ->capture_default_str();
  app.add_option("--model", model, "network with SDF features (default weights/grounding.pt)");
  app.add_option("--model-no-sdf", model_no_sdf, "network without (default weights/grounding_no_sdf.pt)");
  app.add_option("--model-cloud", model_cloud,
                 "network on the raw lifted cloud (default weights/grounding_cloud.pt)");
  app.add_option("--cache-dir", cache_dir, "the rooms' map cache (default as higs_train grounding)");
  bool training_free_only = false;
  std::string relational_config_file;
  app.add_option("--relational-config", relational_config_file,
                 "JSON with sections \"ground\" and \"ground_relational\" for the relational row (default: the "
                 "defaults ground --method relational runs with)");
  app.add_flag("--training-free-only", training_free_only,
               "only the similarity and relational rows (no network is loaded)");
  higs::bench::add_bench_options(app, bo);
  return higs::bench::run_bench(app, bo, argc, argv, [&] {
    using namespace higs;
    const GroundingTrainingConfig tc;  // the world settings the networks were trained with
    std::vector<uint64_t> seeds;
    std::vector<uint64_t> candidates;
    for (uint64_t s = 0; s < 100; ++s) candidates.push_back(s);
    for (uint64_t s = 3000; s < 3120; ++s) candidates.push_back(s);
    for (uint64_t s : candidates) {
      // heldout: every room no network steps on, the validation rooms of
      // the training range excepted (seeds 0..99 are never trained on).
      const std::string room_split = synth::split_for_seed(s, tc.synth.referring);
      const bool take = split == "heldout" ? (s < 3000 || room_split == "test") : room_split == split;
      if (int(seeds.size()) < rooms_wanted && take) seeds.push_back(s);
    }
    RoomMappers mappers;
    mappers.decoder = load_sdf_decoder(cli::default_weights_path("sdf_decoder.pt"));
    mappers.encoders = load_sdf_encoders(cli::sdf_encoder_dir_or_shipped("", 2), 2);
    const std::string vl_path = cli::default_weights_path("vl_decoder.pt");
    mappers.vl_decoder = load_vl_decoder(vl_path);
    mappers.vl_encoders = load_vl_encoders(std::filesystem::path(vl_path).parent_path().string(), 2);
    const std::vector<GroundingRoom> rooms = prepare_grounding_rooms(
        tc, seeds, tc.mapping, mappers, cache_dir.empty() ? default_grounding_cache_dir() : cache_dir, tc.object_points);
    double sdf_vl_mb = 0, vl_mb = 0;
    int utterances = 0;
    for (const auto& r : rooms) {
      sdf_vl_mb += double(r.map_bytes) / 1e6;
      vl_mb += double(r.map.vl_grid_bytes()) / 1e6;
      utterances += int(r.utterances.size());
    }
    const double nr = double(rooms.size());
    struct Row {
      std::string name;
      GroundingEvaluation e;
      double mb;
    };
    std::vector<Row> rows;
    double points_mb = 0;
    PriorBoxes prior;
    std::vector<bool> seen;
    const std::vector<RoomSurface> surfaces = room_surfaces(rooms, mappers.vl_decoder);
    GroundingEvaluation free = similarity_grounding(rooms, surfaces, &points_mb, &prior, &seen);
    const double free_ms = free.ms_per_query;
    const Json relational_json = relational_config_file.empty() ? Json::object() : load_json_file(relational_config_file);
    const FreeGroundingConfig relational_grouping =
        FreeGroundingConfig::from_json(relational_json.value("ground", Json::object()), "ground");
    const RelationalGroundingConfig relational_config =
        RelationalGroundingConfig::from_json(relational_json.value("ground_relational", Json::object()), "ground_relational");
    RelationalDiagnostics relational_diag, compact_diag;
    GroundingEvaluation relational =
        relational_grounding(rooms, surfaces, relational_grouping, relational_config, &relational_diag);
    // The same methods on the maps read back from compact storage.
    const CompactRooms compact = compact_rooms(rooms, surfaces, mappers);
    const std::vector<RoomSurface> compact_surfaces = room_surfaces(compact.rooms, mappers.vl_decoder);
    GroundingEvaluation relational_compact = relational_grounding(compact.rooms, compact_surfaces, relational_grouping,
                                                                  relational_config, &compact_diag);
    for (const auto& [name, path, mb] :
         {std::tuple<std::string, std::string, double>{"network w/ SDF", model.empty() ? cli::default_weights_path("grounding.pt") : model, sdf_vl_mb / nr},
          {"network w/o SDF", model_no_sdf.empty() ? cli::default_weights_path("grounding_no_sdf.pt") : model_no_sdf, vl_mb / nr}}) {
      if (training_free_only) break;
      GroundingNet net = load_grounding_net(path);
      rows.push_back({name, evaluate_grounding(net, rooms, 16, mappers.vl_decoder), mb});
      // The same network choosing among similarity's boxes: its memory is
      // the SDF + VL grids and similarity's points, its time both methods'.
      GroundingEvaluation fused = evaluate_grounding(net, rooms, 16, mappers.vl_decoder, &prior);
      fused.ms_per_query += free_ms;
      rows.push_back({name + " + sim.", std::move(fused), sdf_vl_mb / nr + points_mb});
      rows.push_back({name + ", compact", evaluate_grounding(net, compact.rooms, 16, mappers.vl_decoder),
                      compact.compact_file_mb});
    }
    rows.push_back({"similarity (free)", std::move(free), sdf_vl_mb / nr + points_mb});
    rows.push_back({"similarity + relations", std::move(relational), sdf_vl_mb / nr + points_mb});
    rows.push_back({"relational, compact", std::move(relational_compact), compact.compact_file_mb + points_mb});
    std::string cloud_path = model_cloud;
    if (!training_free_only && cloud_path.empty()) {
      try {
        cloud_path = cli::default_weights_path("grounding_cloud.pt");
      } catch (const Error&) {
        cloud_path.clear();  // not trained yet: the row is left out
      }
    }
    if (training_free_only) {
      std::printf("--training-free-only: the network rows are left out\n");
    } else if (!cloud_path.empty()) {
      GroundingRoomInput cloud = tc.input;
      cloud.kind = "cloud";
      const std::vector<GroundingRoom> cloud_rooms =
          prepare_grounding_rooms(tc, seeds, tc.mapping, mappers, "", tc.object_points, cloud);
      double cloud_mb = 0;
      for (const auto& r : cloud_rooms) cloud_mb += double(r.map_bytes) / 1e6;
      GroundingNet net = load_grounding_net(cloud_path);
      rows.push_back({"network, raw cloud", evaluate_grounding(net, cloud_rooms, 16, mappers.vl_decoder),
                      cloud_mb / double(cloud_rooms.size())});
    } else {
      std::printf("no weights/grounding_cloud.pt: the raw-cloud row is left out (higs_train grounding --input cloud)\n");
    }
    std::printf("\n%zu %s rooms, %d utterances\n", rooms.size(), split.c_str(), utterances);
    std::printf("%-24s %8s %8s %9s %10s %10s\n", "method", "Acc@25", "Acc@50", "mean IoU", "MB/room", "ms/query");
    Json results = Json::object();
    for (const auto& r : rows) {
      std::printf("%-24s %8.3f %8.3f %9.3f %10.3f %10.1f\n", r.name.c_str(), r.e.all.acc25(), r.e.all.acc50(),
                  r.e.all.mean_iou(), r.mb, r.e.ms_per_query);
      results[r.name] = r.e.to_json();
      results[r.name]["mb_per_room"] = r.mb;
      Json ious = Json::array();  // per utterance, for paired comparisons of rows
      for (double v : r.e.answer_iou) ious.push_back(std::round(v * 1e4) / 1e4);
      results[r.name]["answer_iou"] = ious;
    }
    // Where the networks lose: the right object (peak vertex on the target),
    // the chosen proposal's box from the head, from its mask on the lattice
    // and on the surface, the best of all proposals.
    std::printf("\n%-24s %9s %15s %15s %15s %15s\n", "diagnostics @25/@50", "on target", "head box", "lattice mask",
                "surface mask", "best of M");
    const auto pair = [](const higs::GroundingTally& t) { std::printf(" %6.3f / %-6.3f", t.acc25(), t.acc50()); };
    for (const auto& r : rows) {
      if (r.e.oracle.n == 0) continue;  // the similarity row has no proposals
      std::printf("%-24s %9.3f", r.name.c_str(), r.e.on_target_rate());
      pair(r.e.head_box);
      pair(r.e.lattice_box);
      pair(r.e.surface_box);
      pair(r.e.oracle);
      std::printf("\n");
    }
    // Name or relation: how often the answer box is on an object named like
    // the target (the target or a distractor), on an anchor, and the Acc@25 a
    // uniform pick among the named objects would have with exact boxes. The
    // relation share = Acc@25 / named Acc@25; knowing only the name earns
    // about the chance column.
    std::printf("\n%-24s %15s %10s %10s %10s\n", "outcomes @25", "named @25/@50", "on anchor", "chance",
                "relation");
    for (const auto& r : rows) {
      const GroundingOutcomes& o = r.e.outcomes;
      std::printf("%-24s", r.name.c_str());
      pair(o.named);
      std::printf(" %10.3f %10.3f %10.3f\n", o.anchor_rate(), o.chance(),
                  o.named.hit25 ? double(r.e.all.hit25) / o.named.hit25 : 0.0);
    }
    const RelationalDiagnostics& rd = relational_diag;
    std::printf("\nsimilarity + relations: relation applied to %d of %d utterances; target among the candidates "
                "%.3f / %.3f; anchors found %.3f / %.3f (%d anchors)\n",
                rd.applied, utterances, rd.candidates.acc25(), rd.candidates.acc50(), rd.anchors.acc25(),
                rd.anchors.acc50(), rd.anchors.n);
    std::printf("\nmap storage: exact %.3f MB/room as a file (%.3f in grid tensors), compact %.3f MB/room "
                "(x%.2f smaller); at the surface points the compact maps' SDF moved by %.2f / %.2f mm (mean / max) "
                "and their VL features have cosine %.4f / %.4f (mean / min) to the exact maps'\n",
                compact.exact_file_mb, sdf_vl_mb / nr, compact.compact_file_mb,
                compact.compact_file_mb > 0 ? compact.exact_file_mb / compact.compact_file_mb : 0.0,
                1e3 * compact.sdf_mean_abs_m, 1e3 * compact.sdf_max_abs_m, compact.vl_mean_cos, compact.vl_min_cos);
    const std::map<std::string, FrontTally> fronts = anchor_front_check(rooms, surfaces, tc);
    std::printf("\nanchor fronts (left / right) on the ground-truth boxes of oriented objects: correct / opposite / "
                "sideways / none\n");
    Json fronts_json = Json::object();
    for (const auto& [category, t] : fronts) {
      std::printf("  %-12s %4d: %4d / %4d / %4d / %4d\n", category.c_str(), t.n(), t.correct, t.opposite, t.sideways,
                  t.none);
      fronts_json[category] = t.to_json();
    }
    // The utterances whose target the map saw: what the methods do where an
    // answer is possible at all.
    const int n_seen = int(std::count(seen.begin(), seen.end(), true));
    int with_vertex = 0;  // the looser rule training skips by (targets_seen)
    for (const auto& room : rooms) {
      const std::vector<bool> v = targets_seen(room);
      with_vertex += int(std::count(v.begin(), v.end(), true));
    }
    std::printf("\ntargets the map saw (>= %lld surface points in the box grown by 5 cm): %d of %d utterances (%.3f); "
                "targets with a map vertex in their cell (training's skip_unseen_targets rule): %d\n",
                static_cast<long long>(kSeenPoints), n_seen, utterances, utterances ? double(n_seen) / utterances : 0.0,
                with_vertex);
    std::printf("%-24s %15s\n", "on those, Acc@25/@50", "");
    for (auto& r : rows) {
      if (r.e.answer_iou.size() != seen.size()) continue;  // not the same utterances
      GroundingTally t;
      for (size_t i = 0; i < seen.size(); ++i) {
        if (seen[i]) t.add(r.e.answer_iou[i]);
      }
      std::printf("%-24s", r.name.c_str());
      pair(t);
      std::printf("\n");
      results[r.name]["on_seen_targets"] = t.to_json();
    }
    std::printf("\nper relation, Acc@25 / Acc@50:\n%-10s %5s", "relation", "n");
    for (const auto& r : rows) std::printf("  %-19s", r.name.c_str());
    std::printf("\n");
    for (const auto& [rel, t] : rows[0].e.by_relation) {
      std::printf("%-10s %5d", rel.c_str(), t.n);
      for (const auto& r : rows) {
        const auto& x = r.e.by_relation.at(rel);
        std::printf("  %8.3f / %-8.3f", x.acc25(), x.acc50());
      }
      std::printf("\n");
    }
    if (!bo.json_file.empty()) {
      bench::write_json(bo.json_file, {{"bench", "bench_grounding"},
                                       {"split", split},
                                       {"seeds", seeds},
                                       {"utterances", utterances},
                                       {"relational_diagnostics", relational_diag.to_json()},
                                       {"map_storage", compact.to_json()},
                                       {"anchor_fronts", fronts_json},
                                       {"utterances_with_seen_target", n_seen},
                                       {"utterances_with_target_vertex", with_vertex},
                                       {"relational_config", {{"ground", relational_grouping.to_json()},
                                                              {"ground_relational", relational_config.to_json()}}},
                                       {"results", results}});
    }
    return 0;
  });
}
