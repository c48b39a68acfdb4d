// An SDF map on disk: a .higs file (core/map/map_file.h) with one or more
// submaps, each holding
//   grid "sdf":      the SDF feature grid of the submap (its own frame),
//   grid "observed": optional, one dense level of 1 feature: 1 at lattice
//                    vertices whose surroundings were observed, else 0;
//                    meshing and evaluation stay inside observed space,
//   grid "vl":       optional, the vision-language grid (sparse levels,
//                    vl_field.h), decoded by the VL decoder,
// and T_world_submap; one decoder record {"name": "sdf", "content_hash": ...}
// shared by all submaps, plus {"name": "vl", ...} when a submap has a VL grid. The decoder weights live in their own file
// (models/decoders/sdf_decoder.h); loading checks that the given decoder is
// the one the map was optimised with. Maps of several submaps (local SLAM)
// are read through their fused world field (fused_sdf_field.h).
#pragma once
#include <torch/types.h>

#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"
#include "core/map/map_file.h"
#include "models/fields/fused_sdf_field.h"
#include "models/fields/sdf_field.h"
#include "models/fields/vl_field.h"

namespace higs {

struct SdfSubmap {
  SdfField field{nullptr};             // grid + the shared decoder + T_world_submap
  HierarchicalGrid observed{nullptr};  // may be null (everything in the box counts as observed)
  HierarchicalGrid vl{nullptr};        // may be null (no vision-language features)
};

struct SdfMap {
  std::vector<SdfSubmap> submaps;
  Json info = Json::object();  // free-form record (dataset, timings, config)
  // module_content_hash of the VL decoder the "vl" grids were mapped with
  // ("" when no submap has one).
  std::string vl_decoder_hash;

  static SdfMap single(SdfField field, HierarchicalGrid observed = HierarchicalGrid(nullptr),
                       Json info = Json::object());
  bool empty() const { return submaps.empty(); }
  int num_submaps() const { return int(submaps.size()); }
  // The field and observed grid of a single-submap map; throw higs::Error
  // naming `what` when the map has several submaps (or none).
  SdfField field(const char* what = "this operation") const;
  HierarchicalGrid observed(const char* what = "this operation") const;
  // The world field over all submaps (one module per call; cheap).
  FusedSdfField fused() const;
  // Feature bytes of every SDF grid (not the decoder, not the observed or VL grids).
  int64_t grid_bytes() const;
  // Bytes of every VL grid (features and lookup tensors).
  int64_t vl_grid_bytes() const;
  bool has_vl() const;
};

// storage: map_file.h's MapStorage (exact by default; compact for
// finished maps, about a quarter of the bytes).
void save_sdf_map(const std::string& path, const SdfMap& map, MapStorage storage = MapStorage::exact);

// Throws higs::Error naming the file when a submap has no "sdf" grid, or when
// `decoder` is not the decoder the map names (unless allow_other_decoder).
SdfMap load_sdf_map(const std::string& path, SdfDecoder decoder,
                    bool allow_other_decoder = false, torch::Device device = torch::kCPU);

// The VL field of submap `submap` (the map's VL grid + `decoder`). Throws
// higs::Error naming `map_path` when the submap has no VL grid or when the
// map was mapped with another VL decoder (unless allow_other_decoder).
VlField sdf_map_vl_field(const SdfMap& map, VlDecoder decoder, const std::string& map_path,
                         size_t submap = 0, bool allow_other_decoder = false);

// points: [N,3] float32 world -> [N] bool, true where some submap observed
// the point: all 8 surrounding vertices of its observed grid are 1 (its box
// without an observed grid); false outside every box.
torch::Tensor observed_mask(const SdfMap& map, const torch::Tensor& points_world);

}  // namespace higs
