// The grounding network end to end on two tiny rooms: `higs_train grounding`
// maps and caches the rooms, trains, writes weights + sidecar; a resumed run
// repeats the loss curve of an uninterrupted one; `--from` fine-tunes a
// network from its weights; `higs_infer ground --model` answers a query on a
// cached map with the network.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "core/base/config.h"
#include "models/grounding/grounding_net.h"
#include "support/test_util.h"

namespace higs {
namespace {

// Rooms 3002 and 3003 hold referring expressions; 8 frames at 80 x 60, a
// short mapping and a tiny network keep each run to seconds.
const char* kTinyGrounding =
    " --set train_grounding.train_seeds=[3002,3003] --set train_grounding.frames_per_scene=8"
    " --set train_grounding.width=80 --set train_grounding.height=60"
    " --set train_grounding.mapping.mapping.epochs=3 --set train_grounding.object_points=20000"
    " --set train_grounding.max_utterances_per_room=8 --set train_grounding.utterances_per_item=4"
    " --set train_grounding.net.max_vertices=512 --set train_grounding.net.encoder_channels=16"
    " --set train_grounding.net.encoder_blocks=1 --set train_grounding.net.text_width=16"
    " --set train_grounding.net.text_layers=1 --set train_grounding.net.decoder_width=16"
    " --set train_grounding.net.decoder_layers=2 --set train_grounding.net.queries=4"
    " --set train_grounding.net.align_dim=8 --set train_grounding.swa_epochs=1";

std::vector<double> loss_curve(const Json& sidecar) {
  std::vector<double> out;
  for (const auto& e : sidecar.at("loss_history")) out.push_back(e.at("total").get<double>());
  return out;
}

TEST(GroundingCli, TrainsResumesAndGroundsWithTheNetwork) {
  const std::string dir = test::temp_dir("grounding_cli");
  const std::string train = "HIGS_CACHE_DIR=" + dir + "/cache " + test::bin("higs_train") + " --quiet grounding";
  auto r = test::run_command(train + " --out " + dir + "/full.pt --epochs 3" + kTinyGrounding);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json full = load_json_file(dir + "/full.json");
  EXPECT_EQ(full["world_size"], 1);
  EXPECT_EQ(full["rooms"]["train"].get<int>() + full["rooms"]["val"].get<int>(), 2);
  EXPECT_GT(full["final_metrics"]["training"]["all"]["queries"].get<int>(), 0);
  EXPECT_GE(full["rooms"]["train_utterances_unseen_target"].get<int>(), 0);
  EXPECT_LE(full["rooms"]["train_utterances_unseen_target"].get<int>(), full["rooms"]["train_utterances"].get<int>());
  EXPECT_GT(full["config"]["net"]["vocabulary"]["words"].size(), 10u);
  ASSERT_EQ(loss_curve(full).size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(dir + "/cache/grounding_rooms/room_3002.higs"));

  // Two epochs, then resume to three: the same curve (maps now from the cache).
  r = test::run_command(train + " --out " + dir + "/part.pt --epochs 2" + kTinyGrounding);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(train + " --out " + dir + "/part.pt --epochs 3 --resume" + kTinyGrounding);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json resumed = load_json_file(dir + "/part.json");
  EXPECT_EQ(resumed["resumed_from_epoch"], 2);
  const auto a = loss_curve(full), b = loss_curve(resumed);
  ASSERT_EQ(b.size(), a.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(b[k], a[k], 1e-4 * std::max(1.0, std::abs(a[k]))) << "epoch " << k;

  // Three epochs extended to four: the weights a four-epoch run averages
  // (swa_epochs 1: the last epoch's alone, not the third's too).
  r = test::run_command(train + " --out " + dir + "/full4.pt --epochs 4" + kTinyGrounding);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(train + " --out " + dir + "/full.pt --epochs 4 --resume" + kTinyGrounding);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json four = load_json_file(dir + "/full4.json"), extended = load_json_file(dir + "/full.json");
  EXPECT_EQ(extended["resumed_from_epoch"], 3);
  EXPECT_NEAR(extended["final_metrics"]["training"]["all"]["mean_iou"].get<double>(),
              four["final_metrics"]["training"]["all"]["mean_iou"].get<double>(), 1e-4);

  // Fine-tuning at a vanishing learning rate: the network comes back with
  // the weights, config and vocabulary it started from (the tiny net's
  // --set keys are not read: the config is the file's).
  r = test::run_command(train + " --out " + dir + "/ft.pt --epochs 1 --from " + dir + "/full.pt" + kTinyGrounding +
                        " --set train_grounding.learning_rate=1e-12");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  {
    GroundingNet from = load_grounding_net(dir + "/full.pt"), tuned = load_grounding_net(dir + "/ft.pt");
    EXPECT_EQ(tuned->config().to_json(), from->config().to_json());
    const auto before = from->named_parameters(true);
    for (const auto& p : tuned->named_parameters(true)) {
      EXPECT_LT((p.value() - before[p.key()]).abs().max().item<double>(), 1e-6) << p.key();
    }
    const Json ft = load_json_file(dir + "/ft.json");
    EXPECT_EQ(ft["initialised_from"]["file"], dir + "/full.pt");
    EXPECT_EQ(loss_curve(ft).size(), 1u);
  }
  r = test::run_command(train + " --out " + dir + "/ft.pt --resume --from " + dir + "/full.pt" + kTinyGrounding);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("exclude each other"), std::string::npos) << r.output;
  r = test::run_command(train + " --no-sdf --out " + dir + "/ft_no_sdf.pt --from " + dir + "/full.pt" + kTinyGrounding);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("with SDF features"), std::string::npos) << r.output;

  // The network path of `ground` on a cached map.
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --map " + dir +
                        "/cache/grounding_rooms/room_3002.higs --model " + dir + "/full.pt --text \"the chair\" --out " +
                        dir + "/g --truth 0 0 0 1 1 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json g = load_json_file(dir + "/g/boxes.json");
  EXPECT_EQ(g["method"], "network");
  ASSERT_GE(g["boxes"].size(), 1u);
  EXPECT_EQ(g["boxes"][0]["box"].size(), 6u);
  EXPECT_EQ(g["boxes"][0]["head_box"].size(), 6u);
  EXPECT_LE(g["vertices"].get<int>(), 512);
  EXPECT_TRUE(g.contains("top1_iou"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/g/ground.png"));
  // The fused path: similarity's boxes (the same as --method similarity
  // writes), those a proposal landed on first, in the proposals' order.
  const std::string room = " --map " + dir + "/cache/grounding_rooms/room_3002.higs --text \"the chair\"";
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --method similarity" + room + " --out " + dir + "/s");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --method fused --model " + dir + "/full.pt" + room +
                        " --out " + dir + "/f");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json sim = load_json_file(dir + "/s/boxes.json"), fused = load_json_file(dir + "/f/boxes.json");
  EXPECT_EQ(fused["method"], "fused");
  ASSERT_GE(sim["boxes"].size(), 1u);
  ASSERT_EQ(fused["boxes"].size(), std::min<size_t>(5, sim["boxes"].size()));
  std::set<int> ranks;
  bool landed = true;
  int last_unchosen = -1;
  for (const auto& b : fused["boxes"]) {
    const int k = b["similarity_rank"].get<int>();
    ASSERT_LT(size_t(k), sim["boxes"].size());
    EXPECT_EQ(b["box"], sim["boxes"][size_t(k)]["box"]);
    EXPECT_TRUE(ranks.insert(k).second) << "similarity box " << k << " twice";
    if (b.contains("proposal")) {
      EXPECT_TRUE(landed) << "a box a proposal landed on after one none did";
      EXPECT_GE(b["proposal_iou"].get<double>(), 0.25);
      EXPECT_LE(b["confidence"].get<double>(), 1.0);
    } else {
      EXPECT_GT(k, last_unchosen) << "boxes no proposal landed on keep similarity's order";
      last_unchosen = k;
      landed = false;
    }
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/f/ground.png"));
  // The relational path: the chairs similarity finds for "the chair",
  // ordered by their distance to the table's box.
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --method relational --map " + dir +
                        "/cache/grounding_rooms/room_3002.higs --text \"the chair closest to the table\" --out " + dir +
                        "/rel");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json rel = load_json_file(dir + "/rel/boxes.json");
  EXPECT_EQ(rel["method"], "relational");
  EXPECT_EQ(rel["relation"], "closest");
  EXPECT_EQ(rel["target"], "the chair");
  ASSERT_EQ(rel["anchors"].size(), 1u);
  EXPECT_EQ(rel["anchors"][0]["text"], "the table");
  ASSERT_TRUE(rel["relation_applied"].get<bool>());
  ASSERT_GE(rel["boxes"].size(), 1u);
  std::vector<double> anchor = rel["anchors"][0]["box"].get<std::vector<double>>();
  double last_fit = 1e300;
  for (const auto& b : rel["boxes"]) {
    bool found = false;
    for (const auto& s : sim["boxes"]) found = found || s["box"] == b["box"];
    EXPECT_TRUE(found) << "relational box " << b["box"].dump() << " is not one of similarity's for 'the chair'";
    const std::vector<double> v = b["box"].get<std::vector<double>>();
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(0.5 * (v[k] + v[k + 3]) - 0.5 * (anchor[k] + anchor[k + 3]), 2);
    EXPECT_NEAR(b["fit"].get<double>(), -std::sqrt(d2), 1e-4);
    EXPECT_LE(b["fit"].get<double>(), last_fit);
    last_fit = b["fit"].get<double>();
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/rel/ground.png"));
  // Left / right record the anchor's front: a unit xy direction, or null.
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --map " + dir +
                        "/cache/grounding_rooms/room_3002.higs --text \"the chair to the left of the table\" --out " +
                        dir + "/side");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json side = load_json_file(dir + "/side/boxes.json");
  EXPECT_EQ(side["relation"], "left_of");
  ASSERT_EQ(side["anchors"].size(), 1u);
  ASSERT_TRUE(side["anchors"][0].contains("front"));
  const Json& front = side["anchors"][0]["front"];
  if (!front.is_null()) {
    ASSERT_EQ(front.size(), 2u);
    EXPECT_NEAR(std::hypot(front[0].get<double>(), front[1].get<double>()), 1.0, 1e-6);
  }
  EXPECT_FALSE(rel["anchors"][0].contains("front"));  // only left / right
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --method relational" + room.substr(0, room.find(" --text")) +
                        " --text \"the chair next to\" --out " + dir + "/rel2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no anchor words after 'next to'"), std::string::npos) << r.output;
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --method nearest" + room + " --out " + dir + "/n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("network, similarity, fused or relational"), std::string::npos) << r.output;
  // A query the model's vocabulary does not know is refused, naming it.
  r = test::run_command(test::bin("higs_infer") + " --quiet ground --map " + dir +
                        "/cache/grounding_rooms/room_3002.higs --model " + dir + "/full.pt --text \"zebra\" --out " +
                        dir + "/z");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("vocabulary"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace higs
