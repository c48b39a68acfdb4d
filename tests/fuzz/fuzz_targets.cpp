#include "fuzz/fuzz_targets.h"

#include <c10/util/Exception.h>

#include <fstream>
#include <typeinfo>
#include <random>
#include <sstream>

#include "core/base/config.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/data/dataset_util.h"
#include "core/data/synth_dataset.h"
#include "core/geometry/trajectory.h"
#include "core/grid/hierarchical_grid.h"
#include "core/io/image_io.h"
#include "core/io/npy_io.h"
#include "core/io/ply_io.h"
#include "core/io/point_table_io.h"
#include "core/map/map_file.h"
#include "models/decoders/sdf_decoder.h"

namespace higs::fuzz {
namespace {

std::string bytes_of(const std::string& path) { return read_file(path); }

std::string scratch(const std::string& name) {
  static const std::string dir = [] {
    const std::string d = "/tmp/higs_fuzz_seeds_" + std::to_string(::getpid());
    make_dirs(d);
    return d;
  }();
  return dir + "/" + name;
}

std::string map_seed() {
  torch::manual_seed(1);
  GridSpec dense = GridSpec::default_sdf({0, 0, 0}, {1, 0.5, 0.5});
  GridSpec sparse;
  sparse.bounds_min = {0, 0, 0};
  sparse.bounds_max = {1, 0.5, 0.5};
  sparse.levels = {{0.5, 2, false}, {0.25, 2, true}};
  HierarchicalGrid sdf(dense), vl(sparse);
  vl->allocate_near(torch::tensor({{0.3f, 0.2f, 0.2f}}), 0.1);
  HigsMap map;
  Submap sub;
  sub.grids.emplace("sdf", sdf);
  sub.grids.emplace("vl", vl);
  map.submaps.push_back(sub);
  map.decoders.push_back({"sdf", "fnv1a64:0000000000000000"});
  const std::string p = scratch("seed.higs");
  save_map(p, map);
  return bytes_of(p);
}

TriangleMesh small_mesh() {
  TriangleMesh m;
  m.vertices = torch::tensor({{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, 1.f, 0.f}, {0.f, 0.f, 1.f}});
  m.faces = torch::tensor({{0, 1, 2}, {0, 1, 3}}, torch::kInt64);
  m.colors = torch::tensor({{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {9, 9, 9}}, torch::kUInt8);
  return m;
}

std::string ply_seed(PlyFormat format) {
  const std::string p = scratch("seed.ply");
  PlyWriteOptions o;
  o.format = format;
  write_ply(p, small_mesh(), o);
  return bytes_of(p);
}

std::string npy_seed(torch::Dtype dtype) {
  const std::string p = scratch("seed.npy");
  write_npy(p, torch::arange(12, torch::kFloat64).reshape({4, 3}).to(dtype));
  return bytes_of(p);
}

std::string depth_seed() {
  const std::string p = scratch("seed.png");
  write_depth_png(p, torch::linspace(0.5, 3.0, 48).reshape({6, 8}).to(torch::kFloat32), 1000.0);
  return bytes_of(p);
}

std::string decoder_seed() {
  torch::manual_seed(2);
  SdfDecoderConfig c;
  c.hidden_dim = 8;
  SdfDecoder d(c);
  const std::string p = scratch("seed_decoder.pt");
  save_sdf_decoder(p, d);
  return bytes_of(p);
}

std::string synth_config_seed() {
  return Json{{"synth", SynthDatasetConfig().to_json()}}.dump(2);
}

}  // namespace

std::vector<FuzzTarget> fuzz_targets() {
  std::vector<FuzzTarget> t;
  t.push_back({"map_file", ".higs", {map_seed()}, [](const std::string& p) { load_map(p); }});
  t.push_back({"ply", ".ply",
               {ply_seed(PlyFormat::kBinaryLittleEndian), ply_seed(PlyFormat::kAscii),
                ply_seed(PlyFormat::kBinaryBigEndian)},
               [](const std::string& p) { read_ply(p); }});
  t.push_back({"npy", ".npy", {npy_seed(torch::kFloat32), npy_seed(torch::kInt64)},
               [](const std::string& p) { read_npy(p); }});
  t.push_back({"point_text", ".txt", {"x y z\n0 0 0\n1.5 -2 3e-1\n# note\n4,5,6\n"},
               [](const std::string& p) { read_points_file(p); }});
  t.push_back({"depth_png", ".png", {depth_seed()},
               [](const std::string& p) { read_depth_png(p, 1000.0, 65535); }});
  t.push_back({"tum_poses", ".txt",
               {"# timestamp tx ty tz qx qy qz qw\n1.0 0 0 0 0 0 0 1\n1.1 0.1 0 0 0 0 0.0998 0.995\n"},
               [](const std::string& p) { read_tum_trajectory(p); }});
  t.push_back({"kitti_poses", ".txt",
               {"1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.5 0 1 0 0 0 0 1 0.25\n"},
               [](const std::string& p) { read_kitti_trajectory(p); }});
  t.push_back({"seven_scenes_pose", ".txt",
               {"1 0 0 0.1\n0 1 0 0.2\n0 0 1 0.3\n0 0 0 1\n"},
               [](const std::string& p) { validated_pose(read_matrix4_file(p, 0), p, 0); }});
  t.push_back({"sdf_decoder_weights", ".pt", {decoder_seed()}, [](const std::string& p) { load_sdf_decoder(p); }});
  t.push_back({"config_json", ".json", {synth_config_seed()}, [](const std::string& p) {
                 const Json doc = load_json_file(p);
                 SynthDatasetConfig::from_json(doc.value("synth", Json::object()), "synth").validate("synth");
               }});
  return t;
}

std::string mutate(const std::string& seed, uint64_t rng_seed) {
  std::mt19937_64 rng(rng_seed);
  auto pick = [&](uint64_t n) { return n == 0 ? uint64_t(0) : rng() % n; };
  static const char* const kTokens[] = {"nan", "-inf", "1e308", "-1", "0", "4294967295", "18446744073709551617",
                                        "999999999999", "-0", "1e-45", "\n", " ", "}", "{", "\"", ","};
  static const unsigned char kBytes[] = {0x00, 0x01, 0x7f, 0x80, 0xff, 0xfe, 0x20, 0x0a};
  std::string s = seed;
  const int n = 1 + int(pick(4));
  for (int k = 0; k < n; ++k) {
    const uint64_t at = pick(s.size() + 1);
    switch (pick(7)) {
      case 0:  // bit flip
        if (!s.empty()) s[at % s.size()] ^= char(1u << pick(8));
        break;
      case 1:  // boundary byte
        if (!s.empty()) s[at % s.size()] = char(kBytes[pick(sizeof(kBytes))]);
        break;
      case 2:  // insert random bytes
        s.insert(at, std::string(1 + pick(16), char(pick(256))));
        break;
      case 3:  // delete a range
        s.erase(at, 1 + pick(64));
        break;
      case 4:  // truncate
        s.resize(pick(s.size() + 1));
        break;
      case 5: {  // duplicate a chunk
        const uint64_t from = pick(s.size() + 1), len = pick(128);
        s.insert(at, s.substr(from, len));
        break;
      }
      default:  // a number-like token
        s.insert(at, kTokens[pick(sizeof(kTokens) / sizeof(kTokens[0]))]);
    }
  }
  return s;
}

std::string run_one(const FuzzTarget& target, const std::string& bytes, const std::string& path, bool* accepted) {
  if (accepted) *accepted = false;
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
  }
  try {
    target.parse(path);
    if (accepted) *accepted = true;
  } catch (const Error&) {
    return "";  // the contract: a clean, named error
  } catch (const c10::Error& e) {
    return std::string("c10::Error: ") + e.what_without_backtrace();
  } catch (const std::bad_alloc&) {
    return "std::bad_alloc";
  } catch (const std::exception& e) {
    return std::string("uncaught ") + typeid(e).name() + ": " + e.what();
  } catch (...) {
    return "unknown exception";
  }
  return "";
}

}  // namespace higs::fuzz
