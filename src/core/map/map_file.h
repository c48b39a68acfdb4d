// The .higs map file (docs/ARCHITECTURE.md): one torch serialize archive holding
// a JSON metadata record and the feature / lookup tensors of every submap.
//
// Archive keys:
//   "meta"                          string: the JSON record below
//   "s<i>.<grid>.l<l>.features"     F_l of grid <grid> of submap i
//   "s<i>.<grid>.l<l>.index"        Q_l (sparse levels only)
// or, in a compact map (MapStorage::compact, core/map/grid_codec.h):
//   "s<i>.<grid>.l<l>.codes"        uint8 [N_l, d_l] 8-bit feature codes
//   "s<i>.<grid>.l<l>.range"        float32 [2, d_l] per column lo and step
//   "s<i>.<grid>.l<l>.occupancy"    uint8 occupancy bits of Q_l (sparse levels;
//                                   the rows are stored in vertex order)
// JSON record:
//   {"format": "higs-map", "format_version": 1,
//    "created": {"by": "higs 0.1.0 (hash)", "utc": "..."},
//    "submaps": [{"T_world_submap": [16 numbers, row-major],
//                 "grids": {"<grid>": <GridSpec JSON>, ...}}, ...],
//    "decoders": [{"name": "sdf", "content_hash": "fnv1a64:..."}, ...],
//    "checksums": {"<archive key>": "fnv1a64:...", ...},   (version 2)
//    "storage": "exact" | "compact",                        (version 3)
//    "info": {...free-form...}}
// Writes go to a temporary file that is renamed into place, so a crash never
// leaves a half-written map. Loading checks the archive's CRC-32 of every
// record, the per-tensor checksums, the format, the version, rigid submap
// poses, finite features, the tensor shapes against each GridSpec and the
// lookup-index range, and names the file in every error.
#pragma once
#include <torch/nn/module.h>

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"

namespace higs {

constexpr int kMapFormatVersion = 3;  // 2: per-tensor checksums; 3: storage (1 and 2 are still read)

// How save_map stores the grids. exact: the features as they are (float32)
// and the int32 lookup tensors; loading gives back the same tensors bit for
// bit. compact: 8-bit features and occupancy bits (grid_codec.h), about a
// quarter of the bytes; loaded features are float32 within half a step of
// their column (step = the column's range / 255) and a sparse level's rows
// come back in vertex order (the same field; every query is unchanged up to
// that rounding). Meant for storing and sending finished maps; mapping
// further from a compact map starts from the rounded features.
enum class MapStorage { exact, compact };
const char* map_storage_name(MapStorage storage);
// "exact" or "compact"; throws higs::Error naming `what` otherwise.
MapStorage map_storage_from_name(const std::string& name, const std::string& what = "map storage");

struct DecoderRef {
  std::string name;          // e.g. "sdf", "vl"
  std::string content_hash;  // module_content_hash() of the decoder used with the map
};

struct Submap {
  Eigen::Matrix4d T_world_submap = Eigen::Matrix4d::Identity();
  // Named grids of the submap, e.g. "sdf" (dense) and "vl" (sparse).
  std::map<std::string, HierarchicalGrid> grids;
};

struct HigsMap {
  std::vector<Submap> submaps;
  std::vector<DecoderRef> decoders;
  Json info = Json::object();
};

// Saves atomically. Throws higs::Error naming the file on IO failure.
void save_map(const std::string& path, const HigsMap& map, MapStorage storage = MapStorage::exact);

// Loads and validates; grids are created on `device`. Throws higs::Error
// naming the file for a wrong format or version, a truncated/corrupt archive
// and tensors that do not match their GridSpec.
HigsMap load_map(const std::string& path, torch::Device device = torch::kCPU);

// Stable content hash of a module's parameters and buffers (names, dtypes,
// shapes and bytes; FNV-1a 64): "fnv1a64:<16 hex digits>".
std::string module_content_hash(const torch::nn::Module& module);

// Throws higs::Error when the map names decoder `name` with another hash
// than `module` has (or does not name it at all).
void check_decoder_hash(const HigsMap& map, const std::string& name,
                        const torch::nn::Module& module, const std::string& map_path);

}  // namespace higs
