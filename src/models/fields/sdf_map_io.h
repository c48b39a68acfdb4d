// An SDF map on disk: a .higs file (core/map_file.h) with one submap holding
//   grid "sdf":      the SDF feature grid of the field,
//   grid "observed": optional, one dense level of 1 feature: 1 at lattice
//                    vertices whose surroundings were observed, else 0;
//                    meshing and evaluation stay inside observed space,
// and decoder record {"name": "sdf", "content_hash": ...}. The decoder
// weights live in their own file (models/sdf_decoder.h); loading checks that
// the given decoder is the one the map was optimised with.
#pragma once
#include <torch/types.h>

#include <string>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"
#include "models/fields/sdf_field.h"

namespace higs {

struct SdfMap {
  SdfField field{nullptr};
  HierarchicalGrid observed{nullptr};  // may be null (everything counts as observed)
  Json info = Json::object();          // free-form record (dataset, timings, config)
};

void save_sdf_map(const std::string& path, const SdfMap& map);

// Throws higs::Error naming the file when the map has no "sdf" grid, or when
// `decoder` is not the decoder the map names (unless allow_other_decoder).
SdfMap load_sdf_map(const std::string& path, SdfDecoder decoder,
                    bool allow_other_decoder = false, torch::Device device = torch::kCPU);

// points: [N,3] float32 world -> [N] bool, true where all 8 surrounding
// vertices of the observed grid are 1 (all true without an observed grid;
// false outside its bounds).
torch::Tensor observed_mask(const SdfMap& map, const torch::Tensor& points_world);

}  // namespace higs
