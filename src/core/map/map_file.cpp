#include "core/map/map_file.h"

#include <chrono>
#include <ctime>
#include <sstream>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/fnv_hash.h"
#include "core/base/version.h"
#include "core/io/zip_check.h"
#include "core/map/grid_codec.h"

namespace higs {
namespace {

constexpr const char* kFormatName = "higs-map";

std::string tensor_key(size_t submap, const std::string& grid, int level, const char* what) {
  return "s" + std::to_string(submap) + "." + grid + ".l" + std::to_string(level) + "." + what;
}

Json pose_to_json(const Eigen::Matrix4d& T) {
  Json a = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(T(r, c));
  return a;
}

Eigen::Matrix4d pose_from_json(const Json& a, const std::string& where) {
  if (!a.is_array() || a.size() != 16) throw Error(where + ": T_world_submap needs 16 numbers");
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) {
    if (!a[i].is_number()) throw Error(where + ": T_world_submap holds a non-number");
    T(i / 4, i % 4) = a[i].get<double>();
  }
  if (!T.allFinite()) throw Error(where + ": T_world_submap is not finite");
  // A submap pose is rigid: orthonormal rotation with det +1, last row 0 0 0 1
  // (a scaled or sheared pose would stretch every distance the map answers).
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-5 || R.determinant() < 0 ||
      (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    throw Error(where + ": T_world_submap is not a rigid transform (rotation off orthonormal by " +
                std::to_string(ortho) + ", det " + std::to_string(R.determinant()) + ")");
  }
  return T;
}

// Adds a tensor's dtype, shape and bytes to h.
void hash_tensor(uint64_t& h, const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
  const std::string meta = std::string(c10::toString(c.scalar_type())) + c10::str(c.sizes());
  fnv1a64_update(h, meta.data(), meta.size());
  fnv1a64_update(h, c.data_ptr(), c.numel() * c.element_size());
}

// ": <what>" of an exception, or nothing when it has no message.
std::string detail(const std::exception& e) {
  const std::string w = e.what();
  return w.empty() ? std::string() : ": " + w.substr(0, 200);
}

// Content hash of one tensor (dtype, shape and bytes): the per-tensor
// checksum recorded in the metadata (format version 2).
std::string tensor_checksum(const torch::Tensor& t) {
  uint64_t h = kFnv1a64Seed;
  hash_tensor(h, t);
  return fnv1a64_text(h);
}

HigsMap map_from_archive(torch::serialize::InputArchive& archive, const Json& meta,
                         const std::string& where, torch::Device device);

// Level l of a grid as compact storage writes it: codes, range and (sparse)
// occupancy bits, the rows in vertex order.
template <typename Write>
void write_compact_level(size_t submap, const std::string& name, const HierarchicalGrid& grid, int l, Write&& write) {
  const std::string prefix = tensor_key(submap, name, l, "");  // "s<i>.<grid>.l<l>."
  torch::Tensor rows = grid->level_features(l).detach().to(torch::kCPU);
  if (grid->spec().levels[l].sparse) {
    const torch::Tensor index = grid->level_index(l).to(torch::kCPU).contiguous();
    const torch::Tensor order = rows_in_vertex_order(index);
    TORCH_CHECK(order.size(0) == rows.size(0), prefix, "features: ", rows.size(0), " feature rows but ", order.size(0),
                " vertices refer to one; compact storage keeps the rows of vertices only");
    rows = rows.index_select(0, order);
    write(prefix + "occupancy", pack_occupancy(index), true);
  }
  const QuantizedRows q = quantize_rows(rows);
  write(prefix + "codes", q.codes, false);
  write(prefix + "range", q.range, false);
}

}  // namespace

const char* map_storage_name(MapStorage storage) {
  return storage == MapStorage::compact ? "compact" : "exact";
}

MapStorage map_storage_from_name(const std::string& name, const std::string& what) {
  if (name == "exact") return MapStorage::exact;
  if (name == "compact") return MapStorage::compact;
  throw Error(what + " must be \"exact\" or \"compact\", not \"" + name + "\"");
}

void save_map(const std::string& path, const HigsMap& map, MapStorage storage) {
  Json meta = {{"format", kFormatName},
               {"format_version", kMapFormatVersion},
               {"storage", map_storage_name(storage)},
               {"created", {{"by", std::string("higs ") + version() + " (" + git_hash() + ")"},
                            {"utc", utc_now()}}},
               {"info", map.info}};
  torch::serialize::OutputArchive archive;
  Json submaps = Json::array();
  Json checksums = Json::object();
  auto write = [&](const std::string& key, const torch::Tensor& t, bool is_buffer) {
    checksums[key] = tensor_checksum(t);
    archive.write(key, t, is_buffer);
  };
  for (size_t s = 0; s < map.submaps.size(); ++s) {
    const Submap& sub = map.submaps[s];
    Json grids = Json::object();
    for (const auto& [name, grid] : sub.grids) {
      TORCH_CHECK(!grid.is_empty(), "save_map: grid '", name, "' of submap ", s, " is empty");
      grids[name] = grid->spec().to_json();
      for (int l = 0; l < grid->num_levels(); ++l) {
        if (storage == MapStorage::compact) {
          write_compact_level(s, name, grid, l, write);
          continue;
        }
        write(tensor_key(s, name, l, "features"), grid->level_features(l).detach().to(torch::kCPU).contiguous(),
              false);
        if (grid->spec().levels[l].sparse) {
          write(tensor_key(s, name, l, "index"), grid->level_index(l).to(torch::kCPU).contiguous(), true);
        }
      }
    }
    submaps.push_back({{"T_world_submap", pose_to_json(sub.T_world_submap)}, {"grids", grids}});
  }
  meta["submaps"] = submaps;
  Json decoders = Json::array();
  for (const auto& d : map.decoders) decoders.push_back({{"name", d.name}, {"content_hash", d.content_hash}});
  meta["decoders"] = decoders;
  meta["checksums"] = checksums;
  archive.write("meta", c10::IValue(meta.dump()));

  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

HigsMap load_map(const std::string& path, torch::Device device) {
  const std::string bytes = read_file(path);
  const std::string where = "map file '" + path + "'";
  if (bytes.size() < 4 || bytes.compare(0, 2, "PK") != 0) {
    throw Error(where + " is not a .higs map (no archive header)");
  }
  verify_zip_archive(bytes, where);
  torch::serialize::InputArchive archive;
  Json meta;
  try {
    archive.load_from(bytes.data(), bytes.size());
    c10::IValue text;
    archive.read("meta", text);
    meta = Json::parse(text.toStringRef());
  } catch (const c10::Error& e) {
    throw Error(where + " is truncated or corrupt: " + e.what_without_backtrace());
  } catch (const Json::exception& e) {
    throw Error(where + " has an unreadable metadata record: " + e.what());
  } catch (const std::exception& e) {  // LibTorch's unpickler reports with other types
    throw Error(where + " is corrupt: its records cannot be unpickled" + detail(e));
  }
  if (meta.value("format", std::string()) != kFormatName) throw Error(where + " is not a .higs map");
  const int version = meta.value("format_version", -1);
  if (version < 1 || version > kMapFormatVersion) {
    throw Error(where + " has format version " + std::to_string(version) + "; this build reads versions 1 to " +
                std::to_string(kMapFormatVersion));
  }

  try {
    return map_from_archive(archive, meta, where, device);
  } catch (const Json::exception& e) {
    throw Error(where + " has a malformed metadata record: " + e.what());
  } catch (const Error& e) {
    const std::string msg = e.what();
    throw Error(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
  } catch (const std::exception& e) {
    throw Error(where + " is corrupt: its tensors cannot be unpickled" + detail(e));
  }
}

namespace {
HigsMap map_from_archive(torch::serialize::InputArchive& archive, const Json& meta,
                         const std::string& where, torch::Device device) {
  // Version 2 records a checksum per tensor; version 1 maps rely on the
  // archive's CRC-32 alone.
  const bool checked = meta.value("format_version", 1) >= 2;
  const Json checksums = meta.value("checksums", Json::object());
  if (checked && !checksums.is_object()) throw Error(where + " has no tensor checksums");
  auto verify = [&](const std::string& key, const torch::Tensor& t) {
    if (!checked) return;
    if (!checksums.contains(key) || !checksums[key].is_string()) {
      throw Error(where + " records no checksum for tensor '" + key + "'");
    }
    if (checksums[key].get<std::string>() != tensor_checksum(t)) {
      throw Error(where + ": tensor '" + key + "' does not match its checksum (the file is corrupt)");
    }
  };
  // Version 3 names its storage; older maps are exact.
  const bool compact = map_storage_from_name(meta.value("storage", std::string("exact")), where + ": its storage") ==
                       MapStorage::compact;
  HigsMap map;
  map.info = meta.value("info", Json::object());
  for (const auto& d : meta.value("decoders", Json::array())) {
    map.decoders.push_back({d.at("name").get<std::string>(), d.at("content_hash").get<std::string>()});
  }
  const Json submaps = meta.value("submaps", Json::array());
  for (size_t s = 0; s < submaps.size(); ++s) {
    const std::string sub_where = where + " submap " + std::to_string(s);
    Submap sub;
    sub.T_world_submap = pose_from_json(submaps[s].at("T_world_submap"), sub_where);
    for (const auto& [name, spec_json] : submaps[s].at("grids").items()) {
      const GridSpec spec = GridSpec::from_json(spec_json, "submaps." + std::to_string(s) + ".grids." + name);
      HierarchicalGrid grid(spec, GridInitConfig{"zeros", 0.0, "zeros", 0.0});
      for (int l = 0; l < spec.num_levels(); ++l) {
        torch::Tensor features, index;
        auto read = [&](const char* what, torch::Tensor& t, bool is_buffer) {
          archive.read(tensor_key(s, name, l, what), t, is_buffer);
          verify(tensor_key(s, name, l, what), t);
        };
        try {
          if (compact) {
            QuantizedRows q;
            read("codes", q.codes, false);
            read("range", q.range, false);
            features = dequantize_rows(q);
            if (spec.levels[l].sparse) {
              torch::Tensor bits;
              read("occupancy", bits, true);
              index = index_from_occupancy(bits, spec.resolution(l));
              const int64_t vertices = index.ge(0).sum().item<int64_t>();
              if (vertices != features.size(0)) {
                throw Error(sub_where + " grid '" + name + "' level " + std::to_string(l) + ": " +
                            std::to_string(vertices) + " occupied vertices but " +
                            std::to_string(features.size(0)) + " feature rows");
              }
            }
          } else {
            read("features", features, false);
            if (spec.levels[l].sparse) read("index", index, true);
          }
          const int64_t non_finite =
              features.is_floating_point() ? features.numel() - torch::isfinite(features).sum().item<int64_t>() : 0;
          if (non_finite > 0) {
            throw Error(sub_where + " grid '" + name + "' level " + std::to_string(l) + " holds " +
                        std::to_string(non_finite) + " non-finite feature values");
          }
          grid->set_level(l, features, index);
        } catch (const c10::Error& e) {
          throw Error(sub_where + " grid '" + name + "' level " + std::to_string(l) + ": " +
                      e.what_without_backtrace());
        }
      }
      grid->to(device);
      sub.grids.emplace(name, grid);
    }
    map.submaps.push_back(std::move(sub));
  }
  return map;
}
}  // namespace

std::string module_content_hash(const torch::nn::Module& module) {
  uint64_t h = kFnv1a64Seed;
  auto add = [&h](const std::string& name, const torch::Tensor& t) {
    fnv1a64_update(h, name.data(), name.size());
    hash_tensor(h, t);
  };
  for (const auto& p : module.named_parameters(/*recurse=*/true)) add(p.key(), p.value());
  for (const auto& b : module.named_buffers(/*recurse=*/true)) add(b.key(), b.value());
  return fnv1a64_text(h);
}

void check_decoder_hash(const HigsMap& map, const std::string& name,
                        const torch::nn::Module& module, const std::string& map_path) {
  const std::string have = module_content_hash(module);
  for (const auto& d : map.decoders) {
    if (d.name != name) continue;
    if (d.content_hash == have) return;
    throw Error("map file '" + map_path + "' was built with decoder '" + name + "' " + d.content_hash +
                ", but the loaded decoder is " + have);
  }
  throw Error("map file '" + map_path + "' does not record a decoder named '" + name + "'");
}

}  // namespace higs
