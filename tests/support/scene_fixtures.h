// A synthetic room and an exact map of it, for tracking and SLAM tests: the
// room's frames come from the renderer, and the map's field is the scene's
// exact SDF interpolated at 0.1 m (lattice_sdf_grid + passthrough_decoder),
// so tracking can be checked without fitting a map first.
#pragma once
#include <torch/types.h>

#include <memory>

#include "core/data/synth_dataset.h"
#include "core/synth/sdf.h"
#include "models/fields/sdf_map_io.h"
#include "support/room_fixtures.h"
#include "support/sdf_fixtures.h"

namespace higs::test {

// The room's exact field over the ground-truth mesh's box plus 0.3 m.
inline SdfMap exact_room_map(const SynthDataset& ds) {
  const auto& v = ds.ground_truth()->mesh->vertices;
  const auto lo = std::get<0>(v.min(0)), hi = std::get<0>(v.max(0));
  const Eigen::Vector3d bmin(std::floor(lo[0].item<double>() - 0.3), std::floor(lo[1].item<double>() - 0.3),
                             std::floor(lo[2].item<double>() - 0.3));
  const Eigen::Vector3d bmax(std::ceil(hi[0].item<double>() + 0.3), std::ceil(hi[1].item<double>() + 0.3),
                             std::ceil(hi[2].item<double>() + 0.3));
  const GridSpec spec = GridSpec::default_sdf(bmin, bmax);
  const auto& scene = ds.scene();
  return SdfMap::single(
      SdfField(lattice_sdf_grid(spec, [&scene](const torch::Tensor& p) { return synth::scene_sdf(scene, p); }),
               passthrough_decoder()));
}

}  // namespace higs::test
