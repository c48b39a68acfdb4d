#include "train/grounding/grounding_rooms.h"

#include <ATen/CPUGeneratorImpl.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/fnv_hash.h"
#include "core/base/progress.h"
#include "core/data/synth_dataset.h"
#include "core/map/map_file.h"
#include "core/mesh/mesh_sampling.h"
#include "core/synth/geometry.h"
#include "core/synth/mesh.h"
#include "core/synth/referring.h"
#include "models/grounding/free_grounding.h"
#include "models/grounding/text_tokenizer.h"
#include "slam/semantics/feature_lifting.h"

namespace higs {
namespace {

constexpr int kGroundingCacheVersion = 1;

std::string room_cache_key(const SynthDatasetConfig& world, const SdfMapRunConfig& mapping, const RoomMappers& m) {
  Json key = {{"version", kGroundingCacheVersion},
              {"world", world.to_json()},
              {"mapping", mapping.to_json()},
              {"decoder", module_content_hash(*m.decoder)},
              {"vl_decoder", module_content_hash(*m.vl_decoder)}};
  for (const auto& e : m.encoders) key["encoders"].push_back(module_content_hash(*e));
  for (const auto& e : m.vl_encoders) key["vl_encoders"].push_back(module_content_hash(*e));
  const std::string text = key.dump();
  uint64_t h = kFnv1a64Seed;
  fnv1a64_update(h, text.data(), text.size());
  return fnv1a64_text(h);
}

// Surface samples of every object of the scene, grouped by instance id.
std::map<int, torch::Tensor> object_surface_points(const synth::IndoorScene& scene, int64_t total, uint64_t seed) {
  const synth::SynthGeometry g = synth::make_indoor_geometry(scene);
  const TriangleMesh mesh = synth::geometry_mesh(g);
  const torch::Tensor labels = synth::geometry_mesh_face_labels(g);
  const torch::Tensor object_faces = labels.ge(0).nonzero().squeeze(1);
  std::map<int, torch::Tensor> out;
  if (object_faces.numel() == 0) return out;
  TriangleMesh objects;
  objects.vertices = mesh.vertices;
  objects.faces = mesh.faces.index_select(0, object_faces);
  const SurfaceSamples s = sample_surface(objects, total, seed);
  const torch::Tensor id = labels.index_select(0, object_faces).index_select(0, s.face_ids);
  for (const auto& o : scene.objects) {
    out[o.instance_id] = s.points.index_select(0, id.eq(o.instance_id).nonzero().squeeze(1));
  }
  return out;
}

// The room's map, read from cache_dir when it was made for the same
// world, mapping and networks, else mapped (and cached), and its fine level
// as the network's input (GroundingRoomInput "map").
void mapped_room_scene(GroundingRoom& room, const SynthDataset& ds, const SynthDatasetConfig& world,
                       const SdfMapRunConfig& mapping, const RoomMappers& mappers, const std::string& cache_dir,
                       const std::string& where) {
  const std::string key = room_cache_key(world, mapping, mappers);
  const std::string path = cache_dir.empty() ? "" : cache_dir + "/room_" + std::to_string(room.seed) + ".higs";
  SdfMap map;
  bool cached = false;
  if (!path.empty() && std::filesystem::exists(path)) {
    try {
      map = load_sdf_map(path, mappers.decoder);
      cached = map.info.value("grounding_cache_key", std::string()) == key && map.has_vl();
    } catch (const Error&) {
      cached = false;  // damaged or foreign: map again
    }
  }
  if (!cached) {
    const auto t0 = Clock::now();
    SdfMapRunConfig c = mapping;
    c.mapping.vl.semantics = "on";
    SdfMapRunResult r =
        run_sdf_mapping(ds, mappers.decoder, c, mappers.encoders, mappers.vl_decoder, mappers.vl_encoders, false);
    map = std::move(r.map);
    map.info["grounding_cache_key"] = key;
    map.info["seed"] = room.seed;
    if (!path.empty()) save_sdf_map(path, map);
    room.mapping_s = seconds_since(t0);
  }
  set_grounding_room_map(room, std::move(map), where);
}

// The raw lifted cloud of a room (GroundingRoomInput "cloud").
GroundingScene lifted_cloud_scene(const SynthDataset& ds, const FeatureLiftingConfig& mapping_lifting,
                                  const GroundingRoomInput& input, uint64_t seed, const std::string& where) {
  FeatureLiftingConfig lifting = mapping_lifting;
  lifting.points_per_mask = input.cloud_points_per_mask;
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  std::vector<torch::Tensor> points, features;
  for (int64_t i = 0; i < ds.size(); ++i) {
    const Frame f = ds.frame(i);
    const LiftedFeatures l = lift_frame_features(f, f.T_world_sensor, lifting, gen);
    if (l.points.size(0) == 0) continue;
    auto [p, q] = voxel_downsample_features(l.points, l.features.index_select(0, l.feature_row), input.cloud_voxel_m);
    points.push_back(p);
    features.push_back(q);
  }
  if (points.empty()) throw Error(where + ": no frame lifted a feature point");
  return grounding_scene_from_cloud(torch::cat(points), torch::cat(features), input.cloud_voxel_m);
}

}  // namespace

GroundingRoomInput GroundingRoomInput::from_json(const Json& j, const std::string& path) {
  GroundingRoomInput c;
  ConfigReader r(j, path);
  r.get("kind", c.kind);
  r.get("cloud_voxel_m", c.cloud_voxel_m);
  r.get("cloud_points_per_mask", c.cloud_points_per_mask);
  r.finish();
  c.validate(path);
  return c;
}

Json GroundingRoomInput::to_json() const {
  return {{"kind", kind}, {"cloud_voxel_m", cloud_voxel_m}, {"cloud_points_per_mask", cloud_points_per_mask}};
}

void GroundingRoomInput::validate(const std::string& path) const {
  config_require(kind == "map" || kind == "cloud", config_key_path(path, "kind"), "must be \"map\" or \"cloud\"",
                 kind);
  config_require(std::isfinite(cloud_voxel_m) && cloud_voxel_m > 0, config_key_path(path, "cloud_voxel_m"),
                 "must be > 0", cloud_voxel_m);
  config_require(cloud_points_per_mask > 0, config_key_path(path, "cloud_points_per_mask"), "must be > 0",
                 cloud_points_per_mask);
}

void set_grounding_room_map(GroundingRoom& room, SdfMap map, const std::string& where) {
  room.scene = grounding_scene_from_map(map, where);
  SdfField field = map.submaps[0].field;
  room.scene.surface = project_to_surface(field, room.scene.coords, room.scene.voxel_m);
  room.map_bytes = map.grid_bytes() + map.vl_grid_bytes();
  room.map = std::move(map);
}

std::string default_grounding_cache_dir() {
  if (const char* c = std::getenv("HIGS_CACHE_DIR"); c && *c) return std::string(c) + "/grounding_rooms";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/higs/grounding_rooms";
  return ".higs-cache/grounding_rooms";
}

std::vector<int64_t> query_target_positions(const std::vector<std::string>& words,
                                            const synth::ReferringQuery& query) {
  for (size_t i = 0; i < words.size(); ++i) {
    if (words[i] != query.target.category) continue;
    std::vector<int64_t> out;
    if (!query.target.color.empty() && i > 0 && words[i - 1] == query.target.color) out.push_back(int64_t(i) - 1);
    out.push_back(int64_t(i));
    return out;
  }
  return target_word_positions(words);
}

void decode_grounding_rooms(std::vector<GroundingRoom>& rooms, VlDecoder vl_decoder) {
  Progress progress("decoding VL features", int64_t(rooms.size()));
  for (GroundingRoom& room : rooms) {
    room.scene = decode_scene_features(room.scene, vl_decoder, torch::kHalf);
    progress.advance();
  }
  progress.finish();
}

std::vector<GroundingRoom> prepare_grounding_rooms(const TrainingRoomsConfig& rooms,
                                                   const std::vector<uint64_t>& seeds,
                                                   const SdfMapRunConfig& mapping, const RoomMappers& mappers,
                                                   const std::string& cache_dir, int64_t object_points,
                                                   const GroundingRoomInput& input) {
  input.validate("grounding rooms: input");
  const bool cloud = input.kind == "cloud";
  if (!cloud && (!mappers.decoder || !mappers.vl_decoder)) {
    throw Error("grounding rooms: an SDF and a VL decoder are needed");
  }
  if (!cloud && !cache_dir.empty()) std::filesystem::create_directories(cache_dir);
  std::vector<GroundingRoom> out;
  Progress progress("grounding rooms", int64_t(seeds.size()));
  for (uint64_t seed : seeds) {
    SynthDatasetConfig world = rooms.room_config(seed, true);
    world.utterances = true;
    const SynthDataset ds(world);
    const std::string where = "grounding room " + std::to_string(seed);
    if (ds.utterances().utterances.empty()) {
      // Small or sparse rooms may hold no unambiguous expression: nothing to learn from.
      spdlog::warn("{}: the generator made no referring expression; room skipped", where);
      progress.advance();
      continue;
    }
    GroundingRoom room;
    room.seed = seed;
    room.split = synth::split_for_seed(seed, world.referring);
    if (cloud) {
      const auto t0 = Clock::now();
      room.scene = lifted_cloud_scene(ds, mapping.mapping.vl.lifting, input, seed, where);
      room.map_bytes = room.scene.size() * int64_t(3 + room.scene.vl.size(1)) * 4;
      room.scene.vl = room.scene.vl.to(torch::kHalf);  // subsample_scene returns float32
      room.mapping_s = seconds_since(t0);
    } else {
      mapped_room_scene(room, ds, world, mapping, mappers, cache_dir, where);
    }
    for (const auto& o : ds.ground_truth()->objects) room.objects[o.instance_id] = o;
    for (const auto& [id, pts] : object_surface_points(ds.scene(), object_points, seed + 7)) {
      room.vertex_masks[id] = vertex_mask_of_points(room.scene, pts);
    }
    for (const auto& u : ds.utterances().utterances) {
      room.utterances.push_back(u);
      room.queries.push_back(synth::parse_utterance(ds.scene(), u));
    }
    out.push_back(std::move(room));
    progress.advance();
  }
  progress.finish();
  if (out.empty()) throw Error("grounding rooms: none of the " + std::to_string(seeds.size()) + " rooms has a referring expression");
  return out;
}

}  // namespace higs
