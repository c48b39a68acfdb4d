#include "core/map/map_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cmath>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "support/test_util.h"

namespace higs {
namespace {

namespace fs = std::filesystem;

GridSpec mixed_spec() {
  GridSpec spec;
  spec.bounds_min = {0, 0, 0};
  spec.bounds_max = {2, 1.5, 1};
  spec.levels = {{0.5, 4, false}, {0.25, 8, true}};
  return spec;
}

HigsMap sample_map() {
  torch::manual_seed(3);
  HierarchicalGrid sdf(GridSpec::default_sdf({0, 0, 0}, {2, 1.5, 1}));
  HierarchicalGrid vl(mixed_spec());
  vl->allocate_near(torch::tensor({{0.6f, 0.7f, 0.4f}, {1.6f, 0.2f, 0.9f}}), 0.1);
  HigsMap map;
  Submap sub;
  sub.T_world_submap(0, 3) = 1.5;
  sub.T_world_submap(2, 3) = -0.25;
  sub.grids.emplace("sdf", sdf);
  sub.grids.emplace("vl", vl);
  map.submaps.push_back(sub);
  map.decoders.push_back({"sdf", module_content_hash(*sdf)});
  map.info = {{"scene", "unit-test"}};
  return map;
}

// Expects `fn` to throw higs::Error whose message contains every needle.
template <class Fn>
void expect_error(Fn fn, const std::vector<std::string>& needles) {
  try {
    fn();
    FAIL() << "expected higs::Error";
  } catch (const Error& e) {
    for (const auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
  }
}

TEST(MapFile, RoundTripKeepsEverything) {
  const std::string dir = test::temp_dir("map_roundtrip");
  const std::string path = dir + "/scene.higs";
  const HigsMap map = sample_map();
  save_map(path, map);
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename(), "scene.higs") << "temporary file left behind";
  }
  const HigsMap back = load_map(path);
  ASSERT_EQ(back.submaps.size(), 1u);
  EXPECT_TRUE(back.submaps[0].T_world_submap.isApprox(map.submaps[0].T_world_submap));
  EXPECT_EQ(back.info["scene"], "unit-test");
  ASSERT_EQ(back.decoders.size(), 1u);
  EXPECT_EQ(back.decoders[0].content_hash, map.decoders[0].content_hash);
  for (const auto& [name, grid] : map.submaps[0].grids) {
    const HierarchicalGrid& other = back.submaps[0].grids.at(name);
    EXPECT_EQ(other->spec(), grid->spec());
    for (int l = 0; l < grid->num_levels(); ++l) {
      EXPECT_TRUE(torch::equal(other->level_features(l), grid->level_features(l))) << name << l;
      if (grid->spec().levels[l].sparse) {
        EXPECT_TRUE(torch::equal(other->level_index(l), grid->level_index(l)));
      }
    }
    const torch::Tensor pts = torch::rand({64, 3}) * torch::tensor({2.0f, 1.5f, 1.0f});
    EXPECT_TRUE(torch::allclose(other->query(pts), grid->query(pts)));
  }
  check_decoder_hash(back, "sdf", *map.submaps[0].grids.at("sdf"), path);
}

TEST(MapFile, CompactStorageKeepsEveryQueryWithinItsRounding) {
  const std::string dir = test::temp_dir("map_compact");
  const HigsMap map = sample_map();
  save_map(dir + "/exact.higs", map);
  save_map(dir + "/compact.higs", map, MapStorage::compact);
  const HigsMap back = load_map(dir + "/compact.higs");
  EXPECT_LT(fs::file_size(dir + "/compact.higs"), fs::file_size(dir + "/exact.higs"));
  ASSERT_EQ(back.submaps.size(), 1u);
  EXPECT_TRUE(back.submaps[0].T_world_submap.isApprox(map.submaps[0].T_world_submap));
  EXPECT_EQ(back.info["scene"], "unit-test");
  EXPECT_EQ(back.decoders[0].content_hash, map.decoders[0].content_hash);
  torch::manual_seed(4);
  const torch::Tensor pts = torch::rand({256, 3}) * torch::tensor({2.0f, 1.5f, 1.0f});
  for (const auto& [name, grid] : map.submaps[0].grids) {
    const HierarchicalGrid& other = back.submaps[0].grids.at(name);
    EXPECT_EQ(other->spec(), grid->spec());
    std::vector<torch::Tensor> half_steps;
    for (int l = 0; l < grid->num_levels(); ++l) {
      EXPECT_EQ(other->num_feature_rows(l), grid->num_feature_rows(l)) << name << l;
      if (grid->spec().levels[l].sparse) {
        EXPECT_TRUE(torch::equal(other->level_index(l).ge(0), grid->level_index(l).ge(0))) << name << l;
      }
      // A query is a convex combination of vertex features: it moves by at
      // most what one vertex's feature does.
      const torch::Tensor f = grid->level_features(l).detach();
      half_steps.push_back((f.amax(0) - f.amin(0)) / 255.0 * 0.5 + 1e-6);
    }
    const torch::Tensor bound = torch::cat(half_steps);
    const torch::Tensor err = (other->query(pts) - grid->query(pts)).abs();
    EXPECT_TRUE((err <= bound.unsqueeze(0)).all().item<bool>()) << name << ": " << (err - bound).max();
    EXPECT_GT(err.max().item<double>(), 0.0) << name << ": compact storage is expected to round";
  }
  // Back to exact storage: a float32 file holding the rounded features.
  save_map(dir + "/again.higs", back);
  const HigsMap again = load_map(dir + "/again.higs");
  for (const auto& [name, grid] : back.submaps[0].grids) {
    EXPECT_TRUE(torch::equal(again.submaps[0].grids.at(name)->query(pts), grid->query(pts))) << name;
  }
}

TEST(MapFile, CompactStorageChecksItsTensors) {
  const std::string dir = test::temp_dir("map_compact_bad");
  const std::string path = dir + "/scene.higs";
  save_map(path, sample_map(), MapStorage::compact);
  torch::serialize::InputArchive in;
  in.load_from(path);
  c10::IValue meta;
  in.read("meta", meta);
  Json j = Json::parse(meta.toStringRef());
  EXPECT_EQ(j.at("storage"), "compact");
  EXPECT_TRUE(j.at("checksums").contains("s0.vl.l1.occupancy"));
  EXPECT_FALSE(j.at("checksums").contains("s0.vl.l1.features"));
  // One feature row fewer than occupied vertices.
  torch::serialize::OutputArchive out;
  for (const auto& key : {"s0.sdf.l0.codes", "s0.sdf.l0.range", "s0.sdf.l1.codes", "s0.sdf.l1.range",
                          "s0.vl.l0.codes", "s0.vl.l0.range", "s0.vl.l1.codes", "s0.vl.l1.range",
                          "s0.vl.l1.occupancy"}) {
    torch::Tensor t;
    in.read(key, t, std::string(key).find("occupancy") != std::string::npos);
    if (std::string(key) == "s0.vl.l1.codes") t = t.narrow(0, 1, t.size(0) - 1).clone();
    out.write(key, t);
  }
  j.erase("checksums");
  j["format_version"] = 1;  // version 1 maps carry no checksums; the storage record is still read
  out.write("meta", c10::IValue(j.dump()));
  std::ostringstream s;
  out.save_to(s);
  write_file_atomic(path, s.str());
  expect_error([&] { load_map(path); }, {path, "grid 'vl' level 1", "occupied vertices", "feature rows"});
  expect_error([] { map_storage_from_name("tiny", "--storage"); }, {"--storage", "tiny"});
}

TEST(MapFile, DecoderHashMismatchIsAnError) {
  const HigsMap map = sample_map();
  HierarchicalGrid other(GridSpec::default_sdf({0, 0, 0}, {1, 1, 1}));
  expect_error([&] { check_decoder_hash(map, "sdf", *other, "m.higs"); }, {"m.higs", "sdf"});
  expect_error([&] { check_decoder_hash(map, "vl", *other, "m.higs"); }, {"vl"});
}

TEST(MapFile, TruncatedFileNamesTheFile) {
  const std::string dir = test::temp_dir("map_truncated");
  const std::string path = dir + "/scene.higs";
  save_map(path, sample_map());
  const std::string bytes = read_file(path);
  write_file_atomic(path, bytes.substr(0, bytes.size() / 2));
  expect_error([&] { load_map(path); }, {path, "truncated"});
  write_file_atomic(path, "not a map");
  expect_error([&] { load_map(path); }, {path});
  expect_error([&] { load_map(dir + "/missing.higs"); }, {"missing.higs"});
}

// Offset of the first byte of a record's data in a stored (uncompressed) zip.
size_t record_data_offset(const std::string& bytes, const std::string& name_part) {
  for (size_t at = bytes.find("PK\x03\x04"); at != std::string::npos; at = bytes.find("PK\x03\x04", at + 4)) {
    const auto u16 = [&](size_t o) { return size_t(uint8_t(bytes[o])) | size_t(uint8_t(bytes[o + 1])) << 8; };
    const size_t n = u16(at + 26), e = u16(at + 28);
    if (bytes.substr(at + 30, n).find(name_part) != std::string::npos) {
      return at + 30 + n + e;
    }
  }
  return std::string::npos;
}

TEST(MapFile, FlippedByteInTensorDataIsRejected) {
  const std::string dir = test::temp_dir("map_flip");
  const std::string path = dir + "/scene.higs";
  save_map(path, sample_map());
  std::string bytes = read_file(path);
  // The tensor payloads are the records under "data/"; flip one bit in the first.
  const size_t at = record_data_offset(bytes, "/data/0");
  ASSERT_NE(at, std::string::npos);
  bytes[at + 5] ^= 0x10;
  write_file_atomic(path, bytes);
  expect_error([&] { load_map(path); }, {path, "CRC-32"});
}

TEST(MapFile, FlippedByteInMetadataIsRejected) {
  const std::string dir = test::temp_dir("map_flip_meta");
  const std::string path = dir + "/scene.higs";
  save_map(path, sample_map());
  std::string bytes = read_file(path);
  const size_t at = bytes.find("unit-test");  // inside the JSON record
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'U';
  write_file_atomic(path, bytes);
  expect_error([&] { load_map(path); }, {path, "CRC-32"});
}

TEST(MapFile, RecordsAndChecksPerTensorChecksums) {
  const std::string dir = test::temp_dir("map_checksums");
  const std::string path = dir + "/scene.higs";
  HigsMap map = sample_map();
  save_map(path, map);
  // A consistent archive (CRCs right) whose tensor differs from its recorded checksum.
  torch::serialize::InputArchive in;
  in.load_from(path);
  c10::IValue meta;
  in.read("meta", meta);
  const Json j = Json::parse(meta.toStringRef());
  EXPECT_EQ(j.at("format_version").get<int>(), kMapFormatVersion);
  ASSERT_TRUE(j.at("checksums").contains("s0.sdf.l0.features"));
  torch::serialize::OutputArchive out;
  for (const auto& key : {"s0.sdf.l0.features", "s0.sdf.l1.features", "s0.vl.l0.features", "s0.vl.l1.features"}) {
    torch::Tensor t;
    in.read(key, t);
    if (std::string(key) == "s0.sdf.l1.features") t = t.clone().add_(1e-3);
    out.write(key, t);
  }
  torch::Tensor idx;
  in.read("s0.vl.l1.index", idx, true);
  out.write("s0.vl.l1.index", idx, true);
  out.write("meta", meta);
  std::ostringstream s;
  out.save_to(s);
  write_file_atomic(path, s.str());
  expect_error([&] { load_map(path); }, {path, "s0.sdf.l1.features", "checksum"});
}

TEST(MapFile, NonFiniteFeaturesAreRejected) {
  const std::string path = test::temp_dir("map_nan") + "/nan.higs";
  HigsMap map = sample_map();
  map.submaps[0].grids.at("sdf")->level_features(0).data().index_put_({3, 1}, std::nanf(""));
  save_map(path, map);
  expect_error([&] { load_map(path); }, {path, "grid 'sdf' level 0", "1 non-finite"});
}

TEST(MapFile, NonRigidSubmapPoseIsRejected) {
  const std::string path = test::temp_dir("map_scale") + "/scaled.higs";
  HigsMap map = sample_map();
  map.submaps[0].T_world_submap.topLeftCorner<3, 3>() *= 2.0;
  save_map(path, map);
  expect_error([&] { load_map(path); }, {path, "not a rigid transform"});
  map.submaps[0].T_world_submap.topLeftCorner<3, 3>() = Eigen::Vector3d(1, 1, -1).asDiagonal();  // a reflection
  save_map(path, map);
  expect_error([&] { load_map(path); }, {path, "not a rigid transform"});
}

// Writes an archive by hand with the given metadata and tensors.
void write_archive(const std::string& path, const Json& meta,
                   const std::vector<std::pair<std::string, torch::Tensor>>& tensors) {
  torch::serialize::OutputArchive archive;
  for (const auto& [k, t] : tensors) archive.write(k, t);
  archive.write("meta", c10::IValue(meta.dump()));
  std::ostringstream out;
  archive.save_to(out);
  write_file_atomic(path, out.str());
}

Json meta_for(const GridSpec& spec, int version) {
  Json pose = Json::array();
  for (int i = 0; i < 16; ++i) pose.push_back(i % 5 == 0 ? 1.0 : 0.0);
  return {{"format", "higs-map"},
          {"format_version", version},
          {"submaps", {{{"T_world_submap", pose}, {"grids", {{"sdf", spec.to_json()}}}}}}};
}

TEST(MapFile, WrongVersionIsRejected) {
  const std::string path = test::temp_dir("map_version") + "/v99.higs";
  GridSpec spec = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  write_archive(path, meta_for(spec, 99), {});
  expect_error([&] { load_map(path); }, {path, "version 99"});
}

TEST(MapFile, MismatchedShapeIsRejected) {
  const std::string path = test::temp_dir("map_shape") + "/bad.higs";
  GridSpec spec = GridSpec::default_sdf({0, 0, 0}, {1, 1, 1});
  const int64_t n0 = spec.num_vertices(0), n1 = spec.num_vertices(1);
  write_archive(path, meta_for(spec, 1),  // version 1: no checksums to write by hand
                {{"s0.sdf.l0.features", torch::zeros({n0, 4})},
                 {"s0.sdf.l1.features", torch::zeros({n1 + 1, 4})}});
  expect_error([&] { load_map(path); }, {path, "level 1"});
}

}  // namespace
}  // namespace higs
