#include "models/fields/sdf_map_io.h"

#include "core/base/error.h"
#include "core/map/map_file.h"

namespace higs {

SdfMap SdfMap::single(SdfField field, HierarchicalGrid observed, Json info) {
  SdfMap m;
  m.submaps.push_back({std::move(field), std::move(observed)});
  m.info = std::move(info);
  return m;
}

SdfField SdfMap::field(const char* what) const {
  if (submaps.size() != 1) {
    throw Error(std::string(what) + " needs a map of one submap; this one has " +
                std::to_string(submaps.size()));
  }
  return submaps[0].field;
}

HierarchicalGrid SdfMap::observed(const char* what) const {
  field(what);
  return submaps[0].observed;
}

FusedSdfField SdfMap::fused() const {
  if (submaps.empty()) throw Error("SdfMap: the map has no submaps");
  std::vector<SdfField> fields;
  std::vector<HierarchicalGrid> observed;
  for (const auto& s : submaps) {
    if (!s.field) throw Error("SdfMap: a submap has no SDF field");
    fields.push_back(s.field);
    observed.push_back(s.observed);
  }
  return FusedSdfField(std::move(fields), std::move(observed));
}

int64_t SdfMap::grid_bytes() const {
  int64_t b = 0;
  for (const auto& s : submaps) b += s.field->grid()->total_memory_bytes();
  return b;
}

int64_t SdfMap::vl_grid_bytes() const {
  int64_t b = 0;
  for (const auto& s : submaps) b += s.vl ? s.vl->total_memory_bytes() : 0;
  return b;
}

bool SdfMap::has_vl() const {
  for (const auto& s : submaps) {
    if (s.vl) return true;
  }
  return false;
}

void save_sdf_map(const std::string& path, const SdfMap& map, MapStorage storage) {
  if (map.submaps.empty()) throw Error("save_sdf_map: no SDF field to save to '" + path + "'");
  HigsMap out;
  for (const auto& sm : map.submaps) {
    if (!sm.field) throw Error("save_sdf_map: a submap without SDF field for '" + path + "'");
    SdfField field = sm.field;  // the holder's non-const accessors; same module
    Submap s;
    s.T_world_submap = field->T_world_submap();
    s.grids.emplace("sdf", field->grid());
    if (sm.observed) s.grids.emplace("observed", sm.observed);
    if (sm.vl) s.grids.emplace("vl", sm.vl);
    out.submaps.push_back(std::move(s));
  }
  SdfField first = map.submaps[0].field;
  out.decoders.push_back({"sdf", module_content_hash(*first->decoder())});
  if (map.has_vl()) {
    if (map.vl_decoder_hash.empty()) {
      throw Error("save_sdf_map: '" + path + "' has VL grids but no VL decoder hash");
    }
    out.decoders.push_back({"vl", map.vl_decoder_hash});
  }
  out.info = map.info;
  save_map(path, out, storage);
}

SdfMap load_sdf_map(const std::string& path, SdfDecoder decoder, bool allow_other_decoder,
                    torch::Device device) {
  HigsMap m = load_map(path, device);
  const std::string where = "map file '" + path + "'";
  if (m.submaps.empty()) throw Error(where + " holds no submaps");
  if (!allow_other_decoder) check_decoder_hash(m, "sdf", *decoder, path);
  decoder->to(device);
  SdfMap out;
  for (size_t i = 0; i < m.submaps.size(); ++i) {
    auto& grids = m.submaps[i].grids;
    const std::string sub = where + " submap " + std::to_string(i);
    auto sdf = grids.find("sdf");
    if (sdf == grids.end()) throw Error(sub + " has no \"sdf\" grid");
    SdfSubmap s;
    s.field = SdfField(sdf->second, decoder, m.submaps[i].T_world_submap);
    s.field->to(device);
    auto obs = grids.find("observed");
    if (obs != grids.end()) {
      const GridSpec& spec = obs->second->spec();
      if (spec.num_levels() != 1 || spec.levels[0].feature_dim != 1 || spec.levels[0].sparse) {
        throw Error(sub + ": the \"observed\" grid must have one dense level of 1 feature");
      }
      s.observed = obs->second;
    }
    auto vl = grids.find("vl");
    if (vl != grids.end()) s.vl = vl->second;
    out.submaps.push_back(std::move(s));
  }
  for (const auto& d : m.decoders) {
    if (d.name == "vl") out.vl_decoder_hash = d.content_hash;
  }
  if (out.has_vl() && out.vl_decoder_hash.empty()) {
    throw Error(where + " has VL grids but no \"vl\" decoder record");
  }
  out.info = m.info;
  return out;
}

VlField sdf_map_vl_field(const SdfMap& map, VlDecoder decoder, const std::string& map_path,
                         size_t submap, bool allow_other_decoder) {
  const std::string where = "map file '" + map_path + "'";
  if (submap >= map.submaps.size() || !map.submaps[submap].vl) {
    throw Error(where + " has no vision-language grid (\"vl\") in submap " + std::to_string(submap) +
                "; map a dataset with features without --semantics off");
  }
  if (!allow_other_decoder && module_content_hash(*decoder) != map.vl_decoder_hash) {
    throw Error(where + " was mapped with VL decoder " + map.vl_decoder_hash + ", not with the given one (" +
                module_content_hash(*decoder) + ")");
  }
  const SdfField& f = map.submaps[submap].field;
  return VlField(map.submaps[submap].vl, decoder, f->T_world_submap());
}

torch::Tensor observed_mask(const SdfMap& map, const torch::Tensor& points_world) {
  if (map.submaps.size() == 1 && !map.submaps[0].observed) {
    return torch::ones({points_world.size(0)}, torch::kBool);  // as before: no observed grid = all observed
  }
  return map.fused()->observed_any(points_world);
}

}  // namespace higs
