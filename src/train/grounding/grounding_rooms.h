// The synthetic rooms of grounding training and evaluation: each room is
// mapped once by our pipeline (SDF + VL jointly, higs_infer map's
// run_sdf_mapping without meshing) and cached as a map file, so training
// never re-maps; its network input is the map's fine VL level
// (models/grounding/grounding_scene.h), its targets the referring
// expressions of the synthetic world with their objects' boxes and vertex
// masks (a vertex is 1 when a point of the object's ground-truth surface,
// sampled from the scene mesh, lies in its cell).
//
// The input can instead be the room's raw lifted cloud (GroundingRoomInput
// "cloud": Table 2's "raw point cloud" row): every frame's lifted VL points,
// voxelised at the fine voxel size with mean features; no map, no SDF.
//
// Cache: DIR/room_<seed>.higs holds the map and, in its info record, the
// key it was made for: an FNV-1a hash of the room's world settings, the
// mapping config and the content hashes of the decoders and encoders. A file
// with another key is mapped again and replaced.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/data/dataset.h"
#include "core/synth/types.h"
#include "models/decoders/sdf_decoder.h"
#include "models/decoders/vl_decoder.h"
#include "models/encoders/sdf_encoder.h"
#include "models/encoders/vl_encoder.h"
#include "models/grounding/grounding_scene.h"
#include "slam/mapping/sdf_map_run.h"
#include "train/common/training_rooms.h"

namespace higs {

// The networks that map a room.
struct RoomMappers {
  SdfDecoder decoder{nullptr};
  std::vector<SdfEncoder> encoders;
  VlDecoder vl_decoder{nullptr};
  std::vector<VlEncoder> vl_encoders;
};

struct GroundingRoom {
  uint64_t seed = 0;
  std::string split;  // the referring generator's split of the seed
  SdfMap map;  // the room's map (SDF + VL grids)
  GroundingScene scene;
  std::map<int, ObjectBox> objects;           // by instance id
  std::map<int, torch::Tensor> vertex_masks;  // [G] float32 per object id
  std::vector<synth::Utterance> utterances;
  std::vector<synth::ReferringQuery> queries;  // parsed, one per utterance
  int64_t map_bytes = 0;                       // SDF + VL grids (features and index tensors); a cloud's points + features
  double mapping_s = 0;                        // 0 when read from the cache
};

// What a room's network input is made of.
struct GroundingRoomInput {
  // "map": the fine level of the room's map (SDF + VL, mapped once, cached);
  // "cloud": the raw lifted cloud. Each frame's feature lifting (the
  // mapping's lifting settings with cloud_points_per_mask points per mask) is
  // voxel-downsampled at cloud_voxel_m with mean features, then the frames'
  // voxels are pooled again on the same lattice (a mean of per-frame means:
  // one frame's full cloud at most is in memory), Locate-3D's preparation of
  // a featurised cloud. The room is not mapped; it has no SDF features.
  std::string kind = "map";
  double cloud_voxel_m = 0.1;           // the fine VL level's voxel
  int64_t cloud_points_per_mask = 1500; // dense at 5 cm for the synthetic masks

  static GroundingRoomInput from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

// Makes `map` the room's map and its fine level the room's network input
// (scene, surface projections, map_bytes); objects, vertex masks and
// utterances stay (the vertices come in row-major lattice order, so a map of
// the same lattice, e.g. read back from compact storage, keeps the masks).
void set_grounding_room_map(GroundingRoom& room, SdfMap map, const std::string& where);

// The default cache folder: $HIGS_CACHE_DIR/grounding_rooms, else
// ~/.cache/higs/grounding_rooms, else .higs-cache/grounding_rooms.
std::string default_grounding_cache_dir();

// Maps (or reads from cache_dir, "" = no cache) the rooms of `seeds` with
// the world settings of `rooms`, features and utterances on; with a "cloud"
// input lifts their frames instead (no cache: lifting costs about as much as
// reading a map; room.map stays empty, map_bytes = the cloud's bytes as
// float32 points + features, scene.vl stored as float16). Progress bar
// "grounding rooms". Rooms without any referring expression are skipped
// (with a warning). Throws higs::Error naming the seed of a room without a
// VL grid, and when no room is left.
std::vector<GroundingRoom> prepare_grounding_rooms(const TrainingRoomsConfig& rooms,
                                                   const std::vector<uint64_t>& seeds,
                                                   const SdfMapRunConfig& mapping, const RoomMappers& mappers,
                                                   const std::string& cache_dir, int64_t object_points,
                                                   const GroundingRoomInput& input = GroundingRoomInput());

// Replaces every room's f_i by the VL decoder's unit output, stored as
// float16 (decode_scene_features; ~77 MB per room of 50k vertices instead of
// 154): for networks with vl_input "decoded", decoded once per run.
void decode_grounding_rooms(std::vector<GroundingRoom>& rooms, VlDecoder vl_decoder);

// Positions in `words` (TextVocabulary::tokenize_words of the utterance)
// of the words that name the query's target: the first occurrence of its
// category (compounds joined) and the colour word right before it when the
// name has one. Falls back to target_word_positions(words) when the
// category is not among the words (e.g. truncated).
std::vector<int64_t> query_target_positions(const std::vector<std::string>& words,
                                            const synth::ReferringQuery& query);

}  // namespace higs
