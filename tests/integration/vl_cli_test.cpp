// The vision-language half end to end: `map` maps the VL field with the
// shipped VL decoder whenever the frames carry features (and skips it with
// --semantics off), and `ground` finds a uniquely named object in the map.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "core/base/config.h"
#include "core/data/synth_dataset.h"
#include "core/map/map_file.h"
#include "models/grounding/free_grounding.h"
#include "support/test_util.h"

namespace higs {
namespace {

const char* kSmallRoom =
    " --set synth.render.width=80 --set synth.render.height=60"
    " --set map.mapping.frames_per_batch=4 --set map.mapping.min_rays_per_epoch=0"
    " --set map.metrics.num_samples=20000 --set map.mesh_voxel_m=0.05";

TEST(VlCli, MapWritesTheVlFieldAndItsMetricsAndSemanticsOffSkipsIt) {
  const std::string dir = test::temp_dir("vl_map_cli");
  auto r = test::run_command(test::bin("higs_infer") + " --quiet map --dataset synth:4:8 --out " + dir +
                             "/on --epochs 6" + kSmallRoom);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json m = load_json_file(dir + "/on/metrics.json");
  ASSERT_TRUE(m.contains("vl")) << m.dump();
  const double cos = m["vl"]["mean_cos_sim"].get<double>();
  EXPECT_GT(cos, 0.5);
  EXPECT_LE(cos, 1.0);
  EXPECT_GT(m["vl"]["per_category"].size(), 2u);
  EXPECT_TRUE(m["vl"]["per_category"].contains("wall"));
  EXPECT_EQ(m["mapping"]["history"]["extra"].size(), 6u);
  const HigsMap raw = load_map(dir + "/on/map.higs");
  ASSERT_EQ(raw.submaps.size(), 1u);
  ASSERT_TRUE(raw.submaps[0].grids.count("vl"));
  const GridSpec& vl = raw.submaps[0].grids.at("vl")->spec();
  EXPECT_EQ(vl.num_levels(), 2);
  EXPECT_TRUE(vl.levels[0].sparse && vl.levels[1].sparse);
  EXPECT_EQ(vl.total_feature_dim(), 128);
  EXPECT_EQ(m["vl"]["grid_bytes"].get<int64_t>(), raw.submaps[0].grids.at("vl")->total_memory_bytes());

  r = test::run_command(test::bin("higs_infer") + " --quiet map --dataset synth:4:8 --out " + dir +
                        "/off --epochs 2 --semantics off --storage compact" + kSmallRoom);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json off = load_json_file(dir + "/off/metrics.json");
  EXPECT_FALSE(off.contains("vl"));
  EXPECT_EQ(off["map_storage"], "compact");
  EXPECT_FALSE(load_map(dir + "/off/map.higs").submaps[0].grids.count("vl"));
  // Grounding needs the VL field: a clear error on the SDF-only map.
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --map " + dir + "/off/map.higs --text chair --out " +
                        dir + "/g");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no vision-language grid"), std::string::npos) << r.output;
}

TEST(VlCli, GroundFindsTheUniquelyNamedObject) {
  // synth:0 holds one teal ball (and one black sofa); map 30 frames of it.
  SynthDatasetConfig sc;
  sc.seed = 0;
  sc.frames = 1;
  const SynthDataset ds(sc);
  std::map<std::string, ObjectBox> named;
  for (const auto& o : ds.ground_truth()->objects) named[o.color + " " + o.category] = o;
  ASSERT_TRUE(named.count("teal ball"));
  const ObjectBox& ball = named.at("teal ball");
  const std::string dir = test::temp_dir("vl_ground_cli");
  auto r = test::run_command(test::bin("higs_infer") + " --quiet map --dataset synth:0:30 --out " + dir +
                             "/map --epochs 10 --set synth.render.width=160 --set synth.render.height=120"
                             " --set map.mesh_voxel_m=0.05 --set map.metrics.num_samples=20000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ground_ball = [&](const std::string& map, const std::string& out) {
    return test::run_command(test::bin("higs_infer") + " --quiet ground --map " + map + " --text \"the teal ball\"" +
                             " --out " + out + " --truth " + std::to_string(ball.min.x()) + " " +
                             std::to_string(ball.min.y()) + " " + std::to_string(ball.min.z()) + " " +
                             std::to_string(ball.max.x()) + " " + std::to_string(ball.max.y()) + " " +
                             std::to_string(ball.max.z()));
  };
  r = ground_ball(dir + "/map/map.higs", dir + "/g");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/g/ground.png"));
  const Json b = load_json_file(dir + "/g/boxes.json");
  EXPECT_EQ(b["method"], "relational");  // the default without --model
  EXPECT_FALSE(b["relation_applied"].get<bool>());  // no relation words: similarity of the whole text
  ASSERT_FALSE(b["boxes"].empty());
  EXPECT_GT(b["top1_iou"].get<double>(), 0.25) << b.dump(1);
  EXPECT_GT(b["boxes"][0]["score"].get<double>(), 0.8);

  // The same map in compact storage: a few times smaller, and ground reads it
  // like any map and finds the ball again.
  r = test::run_command(test::bin("higs_infer") + " --quiet compact --map " + dir + "/map/map.higs --out " + dir +
                        "/compact.higs");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json c = load_json_file(dir + "/compact.higs.config.json")["compact"];
  EXPECT_EQ(c["storage"], "compact");
  EXPECT_EQ(c["bytes_out"].get<int64_t>(), int64_t(std::filesystem::file_size(dir + "/compact.higs")));
  EXPECT_LT(3 * c["bytes_out"].get<int64_t>(), c["bytes_in"].get<int64_t>()) << c.dump(1);
  for (const auto& g : c["grids"]) EXPECT_GE(g["max_rounding"].get<double>(), 0.0);
  r = ground_ball(dir + "/compact.higs", dir + "/gc");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(load_json_file(dir + "/gc/boxes.json")["top1_iou"].get<double>(), 0.25);
  // An output that is the input is refused before any work.
  r = test::run_command(test::bin("higs_infer") + " --quiet compact --map " + dir + "/compact.higs --out " + dir +
                        "/compact.higs");
  EXPECT_EQ(r.exit_code, 1);
}

}  // namespace
}  // namespace higs
