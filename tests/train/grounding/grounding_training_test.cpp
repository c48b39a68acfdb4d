// Grounding training: the target words of the generator's utterances, and
// data-parallel steps over two processes (c10d Gloo on 127.0.0.1) against
// one process stepping over the combined items.
#include "train/grounding/grounding_training.h"

#include <gtest/gtest.h>
#include <torch/optim/sgd.h>
#include <torch/serialize.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>

#include "core/base/error.h"
#include "core/data/synth_dataset.h"
#include "core/synth/referring.h"
#include "core/synth/semantics.h"
#include "models/encoders/fpt_block.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(GroundingRooms, TargetWordsOfTheGeneratorsUtterancesMatchTheTextRule) {
  const TextVocabulary tokenizer({}, {"trash_can", "coffee_table", "plant_pot"});
  int checked = 0;
  for (uint64_t seed : {3000u, 3001u, 3002u}) {
    SynthDatasetConfig c;
    c.seed = seed;
    c.frames = 1;
    const SynthDataset ds(c);
    for (const auto& u : ds.utterances().utterances) {
      const auto words = tokenizer.tokenize_words(u.text);
      const auto q = synth::parse_utterance(ds.scene(), u);
      const auto structured = query_target_positions(words, q);
      ASSERT_FALSE(structured.empty()) << u.text;
      EXPECT_EQ(words[size_t(structured.back())], q.target.category) << u.text;
      // The text-only rule inference uses finds the same words.
      EXPECT_EQ(structured, target_word_positions(words)) << u.text;
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
}

// Table 2's raw-cloud input: no map, one row per occupied voxel with its
// mean point inside the voxel and a unit lifted feature, the targets' masks
// on those voxels, and no SDF (a network that reads SDF is refused).
TEST(GroundingTraining, UtterancesAboutTargetsTheMapNeverSawStayOutOfTheSteps) {
  // One room, five utterances; the target of utterances 1 and 3 (object 7)
  // has an empty vertex mask, object 9 has none at all.
  GroundingRoom room;
  for (int k = 0; k < 5; ++k) {
    synth::Utterance u;
    u.text = "u" + std::to_string(k);
    u.target_id = (k == 1 || k == 3) ? 7 : (k == 4 ? 9 : 5);
    room.utterances.push_back(u);
  }
  room.vertex_masks[5] = torch::tensor({0.f, 1.f, 0.f});
  room.vertex_masks[7] = torch::zeros({3});
  const std::vector<bool> seen = targets_seen(room);
  EXPECT_EQ(seen, (std::vector<bool>{true, false, true, false, false}));
  const std::vector<GroundingRoom> rooms{room};
  const auto utterances = [](const GroundingItems& items) {
    std::vector<size_t> all;
    for (const auto& [r, u] : items) all.insert(all.end(), u.begin(), u.end());
    std::sort(all.begin(), all.end());
    return all;
  };
  for (int epoch = 0; epoch < 4; ++epoch) {
    EXPECT_EQ(utterances(epoch_items(rooms, {0}, 2, 0, 3, epoch)), (std::vector<size_t>{0, 1, 2, 3, 4}));
    EXPECT_EQ(utterances(epoch_items(rooms, {0}, 2, 0, 3, epoch, {seen})), (std::vector<size_t>{0, 2}));
    // The per-room cap counts the kept utterances only.
    EXPECT_EQ(utterances(epoch_items(rooms, {0}, 1, 2, 3, epoch, {seen})), (std::vector<size_t>{0, 2}));
    EXPECT_EQ(utterances(epoch_items(rooms, {0}, 1, 2, 3, epoch)).size(), 2u);
  }
}

TEST(GroundingRooms, CloudInputIsTheLiftedCloudVoxelisedWithoutAMap) {
  GroundingTrainingConfig c;
  c.train_seeds = {3002};
  c.frames_per_scene = 4;
  c.width = 160;
  c.height = 120;
  GroundingRoomInput input;
  input.kind = "cloud";
  const std::vector<GroundingRoom> rooms =
      prepare_grounding_rooms(c, c.seeds(), c.mapping, RoomMappers(), "", 20000, input);
  ASSERT_EQ(rooms.size(), 1u);
  const GroundingRoom& room = rooms[0];
  const GroundingScene& s = room.scene;
  EXPECT_TRUE(room.map.submaps.empty());
  EXPECT_FALSE(s.sdf.defined());
  ASSERT_GT(s.size(), 100);
  EXPECT_EQ(s.vl.size(1), 768);
  EXPECT_EQ(room.map_bytes, s.size() * (3 + 768) * 4);
  const torch::Tensor norms = s.vl.to(torch::kFloat32).norm(2, 1);
  EXPECT_LT((norms - 1).abs().max().item<float>(), 2e-3f);  // float16 storage
  // Each row's mean point lies in its own voxel; voxels are unique.
  const torch::Tensor lo = s.ijk.to(torch::kFloat32) * float(input.cloud_voxel_m);
  EXPECT_TRUE(s.coords.ge(lo - 1e-4f).all().item<bool>());
  EXPECT_TRUE(s.coords.le(lo + float(input.cloud_voxel_m) + 1e-4f).all().item<bool>());
  EXPECT_EQ(std::get<0>(torch::unique_dim(s.ijk, 0)).size(0), s.size());
  EXPECT_LE(s.centroid_offset.abs().max().item<float>(), 0.5f + 1e-4f);
  // Every utterance's target has voxels.
  for (const auto& u : room.utterances) EXPECT_GT(room.vertex_masks.at(u.target_id).sum().item<float>(), 0) << u.text;
  // A network on it reads no SDF features.
  GroundingTrainingConfig with_sdf = c;
  with_sdf.input = input;
  try {
    with_sdf.validate("train_grounding");
    ADD_FAILURE() << "a cloud input with use_sdf was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("net.use_sdf"), std::string::npos) << e.what();
  }
  with_sdf.net.use_sdf = false;
  EXPECT_NO_THROW(with_sdf.validate("train_grounding"));
}

// A room without mapping: a lattice of random features, two objects.
GroundingRoom hand_made_room(uint64_t seed) {
  torch::manual_seed(seed);
  GroundingRoom room;
  room.seed = seed;
  const torch::Tensor all =
      torch::stack(torch::meshgrid({torch::arange(8), torch::arange(6), torch::arange(4)}, "ij"), -1).reshape({-1, 3});
  GroundingScene& s = room.scene;
  s.ijk = all.index_select(0, torch::randperm(all.size(0)).slice(0, 0, 120)).contiguous();
  s.voxel_m = 0.1;
  s.cell_origin = Eigen::Vector3d::Constant(-0.05);
  s.coords = s.ijk.to(torch::kFloat32) * 0.1f;
  s.centroid_offset = torch::zeros({120, 3});
  s.vl = torch::randn({120, GroundingNetConfig().vl_dim});  // decoded-feature width
  s.sdf = torch::randn({120, 8}) * 0.1;
  s.neighbours = hash_neighbours(s.ijk, 1);
  const std::vector<std::pair<std::string, std::string>> names{{"chair", "red"}, {"table", ""}};
  for (int id = 0; id < 2; ++id) {
    ObjectBox o;
    o.instance_id = id;
    o.category = names[size_t(id)].first;
    o.min = Eigen::Vector3d(0.1 + 0.3 * id, 0.1, 0.0);
    o.max = o.min + Eigen::Vector3d(0.25, 0.2, 0.3);
    room.objects[id] = o;
    room.vertex_masks[id] = (s.coords.select(1, 0) - float(o.min.x())).abs().lt(0.15f).to(torch::kFloat32);
  }
  const std::vector<std::tuple<std::string, int, synth::NounPhrase>> utts{
      {"the red chair next to the table", 0, {"chair", "red"}},
      {"the table next to the red chair", 1, {"table", ""}},
      {"the biggest table", 1, {"table", ""}}};
  for (const auto& [text, target, phrase] : utts) {
    synth::Utterance u;
    u.text = text;
    u.target_id = target;
    u.relation = "next_to";
    room.utterances.push_back(u);
    synth::ReferringQuery q;
    q.target = phrase;
    room.queries.push_back(q);
  }
  return room;
}

GroundingTrainingConfig tiny_training_config() {
  GroundingTrainingConfig c;
  c.net.encoder_channels = 32;
  c.net.encoder_blocks = 1;
  c.net.encoder_heads = 4;
  c.net.text_width = 32;
  c.net.text_layers = 1;
  c.net.queries = 8;
  c.net.decoder_width = 32;
  c.net.decoder_layers = 2;
  c.net.align_dim = 16;
  c.net.vocabulary = TextVocabulary::from_texts({"the red chair next to the table", "the biggest table"}, {});
  c.net.max_vertices = 100;  // of 120: the items read seeded subsets
  c.utterances_per_item = 2;
  c.items_per_step = 4;
  return c;
}

// Four items per step over two rooms, three steps.
std::vector<std::vector<std::pair<size_t, std::vector<size_t>>>> fixed_steps() {
  return {{{0, {0, 1}}, {1, {2}}, {1, {0, 1}}, {0, {2}}},
          {{1, {1, 2}}, {0, {0}}, {0, {1, 2}}, {1, {0}}},
          {{0, {0, 2}}, {1, {1}}, {1, {0, 2}}, {0, {1}}}};
}

// Runs the fixed steps with `engine` from the same initial weights; SGD, so
// the parameters expose the summed gradients directly (Adam's first steps
// move every weight by +-lr whatever the gradient's size, which would turn
// rounding-level differences of near-zero gradients into lr-sized ones).
std::vector<torch::Tensor> run_fixed_steps(const DistributedContext& engine) {
  at::set_num_threads(1);
  const std::vector<GroundingRoom> rooms{hand_made_room(1), hand_made_room(2)};
  const GroundingTrainingConfig c = tiny_training_config();
  torch::manual_seed(7);
  GroundingNet net(c.net, synthetic_word_vectors(c.net.vocabulary, synth::SemanticTable()));
  net->train();
  torch::optim::SGD sgd(net->parameters(), torch::optim::SGDOptions(0.05));
  uint64_t seed = 0;
  for (const auto& step : fixed_steps()) grounding_training_step(net, sgd, rooms, step, c, engine, ++seed);
  std::vector<torch::Tensor> out;
  for (const auto& p : net->parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST(GroundingDistributed, TwoGlooProcessesStepAsOneOverTheCombinedItems) {
  if (const char* out = std::getenv("HIGS_GROUNDING_DDP_OUT")) {
    // Child mode: one rank of the two-process run.
    const DistributedContext engine = DistributedContext::from_environment(std::chrono::seconds(120));
    ASSERT_EQ(engine.world_size(), 2);
    torch::save(run_fixed_steps(engine), std::string(out) + "/rank" + std::to_string(engine.rank()) + ".pt");
    return;
  }
  const std::string dir = test::temp_dir("grounding_ddp");
  const int port = 20000 + int(::getpid() % 20000);
  const std::string self = test::bin("test_train") + " --gtest_filter=GroundingDistributed.*";
  std::string cmd;
  for (int rank = 0; rank < 2; ++rank) {
    cmd += "RANK=" + std::to_string(rank) + " WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) +
           " HIGS_GROUNDING_DDP_OUT=" + dir + " " + self + " > " + dir + "/rank" + std::to_string(rank) + ".log 2>&1 & ";
  }
  const auto r = test::run_command("(" + cmd + "wait)");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<torch::Tensor> single = run_fixed_steps(DistributedContext());
  for (int rank = 0; rank < 2; ++rank) {
    const std::string file = dir + "/rank" + std::to_string(rank) + ".pt";
    ASSERT_TRUE(std::filesystem::exists(file)) << test::run_command("cat " + dir + "/rank*.log").output;
    std::vector<torch::Tensor> params;
    torch::load(params, file);
    ASSERT_EQ(params.size(), single.size());
    double worst = 0;
    for (size_t k = 0; k < params.size(); ++k) worst = std::max(worst, (params[k] - single[k]).abs().max().item<double>());
    EXPECT_LT(worst, 1e-5) << "rank " << rank;
  }
  // The steps did move the weights (the comparison is not between two untouched copies).
  torch::manual_seed(7);
  const GroundingTrainingConfig c = tiny_training_config();
  GroundingNet fresh(c.net, synthetic_word_vectors(c.net.vocabulary, synth::SemanticTable()));
  double moved = 0;
  const auto p0 = fresh->parameters();
  for (size_t k = 0; k < p0.size(); ++k) moved = std::max(moved, (p0[k] - single[k]).abs().max().item<double>());
  EXPECT_GT(moved, 1e-3);
}

}  // namespace
}  // namespace higs
