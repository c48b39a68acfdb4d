#include "models/fields/sdf_map_io.h"

#include "core/base/error.h"
#include "core/map/map_file.h"

namespace higs {

void save_sdf_map(const std::string& path, const SdfMap& map) {
  if (!map.field) throw Error("save_sdf_map: no SDF field to save to '" + path + "'");
  SdfField field = map.field;  // the holder's non-const accessors; same module
  HigsMap out;
  Submap s;
  s.T_world_submap = field->T_world_submap();
  s.grids.emplace("sdf", field->grid());
  if (map.observed) s.grids.emplace("observed", map.observed);
  out.submaps.push_back(std::move(s));
  out.decoders.push_back({"sdf", module_content_hash(*field->decoder())});
  out.info = map.info;
  save_map(path, out);
}

SdfMap load_sdf_map(const std::string& path, SdfDecoder decoder, bool allow_other_decoder,
                    torch::Device device) {
  HigsMap m = load_map(path, device);
  const std::string where = "map file '" + path + "'";
  if (m.submaps.size() != 1) {
    throw Error(where + " holds " + std::to_string(m.submaps.size()) +
                " submaps; an SDF map holds one");
  }
  auto& grids = m.submaps[0].grids;
  auto sdf = grids.find("sdf");
  if (sdf == grids.end()) throw Error(where + " has no \"sdf\" grid");
  if (!allow_other_decoder) check_decoder_hash(m, "sdf", *decoder, path);
  SdfMap out;
  decoder->to(device);
  out.field = SdfField(sdf->second, decoder, m.submaps[0].T_world_submap);
  out.field->to(device);
  auto obs = grids.find("observed");
  if (obs != grids.end()) {
    const GridSpec& spec = obs->second->spec();
    if (spec.num_levels() != 1 || spec.levels[0].feature_dim != 1 || spec.levels[0].sparse) {
      throw Error(where + ": the \"observed\" grid must have one dense level of 1 feature");
    }
    out.observed = obs->second;
  }
  out.info = m.info;
  return out;
}

torch::Tensor observed_mask(const SdfMap& map, const torch::Tensor& points_world) {
  if (!map.observed) return torch::ones({points_world.size(0)}, torch::kBool);
  torch::NoGradGuard no_grad;
  // Same submap frame as the SDF grid. The query interpolates 0/1 vertex
  // values, so a value of 1 means all 8 cell vertices were observed.
  const Eigen::Matrix4d T = map.field->T_world_submap().inverse();
  auto R = torch::empty({3, 3}, torch::kFloat64);
  auto t = torch::empty({3}, torch::kFloat64);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R[i][j] = T(i, j);
    t[i] = T(i, 3);
  }
  auto p = torch::addmm(t.to(points_world.dtype()), points_world, R.to(points_world.dtype()).t());
  return map.observed->query(p).squeeze(1) > 1.0 - 1e-4;
}

}  // namespace higs
