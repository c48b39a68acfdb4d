// The grounding network on a small random scene: output shapes for M, L_max
// and G, permutation equivariance of the mask logits in the vertices, one
// training step lowering the loss, both configurations (CPU and the paper's
// sizes) running one step, the weight file round trip, the selection prior,
// the spaced query selection against a reference, the decoded input and
// the boxes from a proposal's mask.
#include "models/grounding/grounding_net.h"

#include <gtest/gtest.h>
#include <torch/optim/adam.h>

#include "core/base/error.h"
#include "core/synth/semantics.h"
#include "models/decoders/vl_decoder.h"
#include "models/encoders/fpt_block.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

// G vertices on a random subset of a 7 x 6 x 3 lattice at 0.1 m.
GroundingScene random_scene(int64_t keep, int64_t vl_dim, uint64_t seed) {
  torch::manual_seed(seed);
  const torch::Tensor all = torch::stack(torch::meshgrid({torch::arange(7), torch::arange(6), torch::arange(3)}, "ij"), -1)
                                .reshape({-1, 3});
  GroundingScene s;
  s.ijk = all.index_select(0, torch::randperm(all.size(0)).slice(0, 0, keep)).contiguous();
  s.voxel_m = 0.1;
  s.cell_origin = Eigen::Vector3d::Constant(-0.05);
  s.coords = s.ijk.to(torch::kFloat32) * 0.1f;
  s.centroid_offset = torch::zeros({keep, 3});
  s.vl = torch::randn({keep, vl_dim});
  s.sdf = torch::randn({keep, 8}) * 0.1;
  s.neighbours = hash_neighbours(s.ijk, 1);
  return s;
}

GroundingNetConfig small_config() {
  GroundingNetConfig c;
  c.encoder_channels = 32;
  c.encoder_blocks = 2;
  c.encoder_heads = 4;
  c.text_width = 32;
  c.text_layers = 1;
  c.text_heads = 4;
  c.queries = 6;
  c.decoder_width = 32;
  c.decoder_layers = 2;
  c.decoder_heads = 4;
  c.align_dim = 16;
  c.max_tokens = 8;
  c.vocabulary = TextVocabulary::from_texts({"the red chair next to the table", "the biggest lamp"}, {});
  return c;
}

GroundingNet make_net(const GroundingNetConfig& c) {
  return GroundingNet(c, synthetic_word_vectors(c.vocabulary, synth::SemanticTable()));
}

GroundingTarget target_for(const GroundingScene& s, int64_t length, int64_t word) {
  GroundingTarget t;
  t.boxes = torch::tensor({{0.1f, 0.1f, 0.0f, 0.35f, 0.3f, 0.2f}});
  t.token_mask = torch::zeros({1, length});
  t.token_mask[0][word] = 1;
  t.vertex_mask = (s.coords.slice(1, 0, 1).squeeze(1) < 0.3f).to(torch::kFloat32).unsqueeze(0);
  return t;
}

TEST(GroundingNet, OutputShapes) {
  const GroundingNetConfig c = small_config();
  GroundingNet net = make_net(c);
  const GroundingScene s = random_scene(50, c.vl_dim, 1);
  const TokenBatch batch = net->tokenize({"the red chair next to the table", "the biggest lamp"});
  EXPECT_EQ(batch.tokens.size(1), 7);  // the longest query
  EXPECT_TRUE(batch.padding[1].slice(0, 3).all().item<bool>());
  const auto layers = net->forward(s, batch);
  ASSERT_EQ(int(layers.size()), c.decoder_layers);
  for (const auto& p : layers) {
    EXPECT_EQ(p.token_logits.sizes(), (std::vector<int64_t>{2, c.queries, 7}));
    EXPECT_EQ(p.boxes.sizes(), (std::vector<int64_t>{2, c.queries, 6}));
    EXPECT_EQ(p.mask_logits.sizes(), (std::vector<int64_t>{2, c.queries, 50}));
    EXPECT_TRUE((p.boxes.slice(2, 3, 6) > p.boxes.slice(2, 0, 3)).all().item<bool>());
  }
  const GroundingAnswer a = best_proposal(layers.back(), batch, 0);
  EXPECT_GE(a.proposal, 0);
  EXPECT_LT(a.proposal, c.queries);
  EXPECT_EQ(a.vertex_probability.size(0), 50);
  EXPECT_THROW(net->tokenize({"zebra"}), Error);
}

TEST(GroundingNet, MaskLogitsArePermutationEquivariantInTheVertices) {
  const GroundingNetConfig c = small_config();
  GroundingNet net = make_net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  const GroundingScene s = random_scene(40, c.vl_dim, 2);
  const torch::Tensor perm = torch::randperm(40);
  GroundingScene p = s;
  p.ijk = s.ijk.index_select(0, perm);
  p.coords = s.coords.index_select(0, perm);
  p.centroid_offset = s.centroid_offset.index_select(0, perm);
  p.vl = s.vl.index_select(0, perm);
  p.sdf = s.sdf.index_select(0, perm);
  p.neighbours = hash_neighbours(p.ijk, 1);
  const TokenBatch batch = net->tokenize({"the red chair"});
  const auto a = net->forward(s, batch).back(), b = net->forward(p, batch).back();
  EXPECT_TRUE(torch::allclose(a.mask_logits.index_select(2, perm), b.mask_logits, 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(a.boxes, b.boxes, 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(a.token_logits, b.token_logits, 1e-4, 1e-4));
}

TEST(GroundingNet, OneTrainingStepLowersTheLossOnAFixedBatch) {
  const GroundingNetConfig c = small_config();
  // A fixed initialisation: from some draws the matching changes within
  // five steps and the loss rises (seen once in about a dozen runs).
  torch::manual_seed(5);
  GroundingNet net = make_net(c);
  const GroundingScene s = random_scene(60, c.vl_dim, 3);
  const TokenBatch batch = net->tokenize({"the red chair next to the table", "the biggest lamp"});
  const std::vector<GroundingTarget> targets{target_for(s, batch.tokens.size(1), 2),
                                             target_for(s, batch.tokens.size(1), 2)};
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  const auto loss = [&] { return grounding_loss(net->forward(s, batch), targets, ~batch.padding, {}); };
  const double before = loss().total.item<double>();
  for (int step = 0; step < 5; ++step) {
    adam.zero_grad();
    loss().total.backward();
    adam.step();
  }
  EXPECT_LT(loss().total.item<double>(), before);
}

TEST(GroundingNet, WithoutSdfAndFromARawCloud) {
  GroundingNetConfig c = small_config();
  c.use_sdf = false;
  c.vl_dim = 768;
  GroundingNet net = make_net(c);
  torch::manual_seed(4);
  const torch::Tensor pts = torch::rand({500, 3}) * 0.6;
  const GroundingScene s = grounding_scene_from_cloud(pts, torch::randn({500, 768}), 0.1);
  EXPECT_FALSE(s.sdf.defined());
  EXPECT_LE(s.centroid_offset.abs().max().item<float>(), 0.5f + 1e-5f);
  const auto layers = net->forward(s, net->tokenize({"the lamp"}));
  EXPECT_EQ(layers.back().mask_logits.size(2), s.size());
  // Every point lies in the cell of some row.
  EXPECT_EQ(vertex_mask_of_points(s, pts).sum().item<float>(), float(s.size()));
}

TEST(GroundingNet, BothSizesRunOneStep) {
  for (GroundingNetConfig c : {GroundingNetConfig::cpu(), GroundingNetConfig::paper()}) {
    c.vocabulary = small_config().vocabulary;
    GroundingNet net = make_net(c);
    const GroundingScene s = random_scene(30, c.vl_dim, 5);
    const TokenBatch batch = net->tokenize({"the red chair"});
    torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-4));
    const auto l = grounding_loss(net->forward(s, batch), {target_for(s, batch.tokens.size(1), 1)}, ~batch.padding, {});
    l.total.backward();
    adam.step();
    EXPECT_TRUE(std::isfinite(l.total.item<double>())) << c.decoder_width;
    EXPECT_EQ(net->forward(s, batch).back().token_logits.size(1), c.queries);
  }
}

TEST(GroundingNet, WeightFileRoundTrip) {
  const GroundingNetConfig c = small_config();
  GroundingNet net = make_net(c);
  net->eval();
  const std::string path = test::temp_dir("grounding_net") + "/g.pt";
  save_grounding_net(path, net);
  GroundingNet back = load_grounding_net(path);
  EXPECT_EQ(back->config().vocabulary.words(), c.vocabulary.words());
  torch::NoGradGuard no_grad;
  const GroundingScene s = random_scene(30, c.vl_dim, 6);
  const TokenBatch batch = net->tokenize({"the red chair"});
  EXPECT_TRUE(torch::allclose(net->forward(s, batch).back().boxes, back->forward(s, batch).back().boxes));
}

TEST(GroundingNet, SelectionStartsAsTheTrainingFreeScoreOfTheTargetWords) {
  // At initialisation the relevance of vertex g is 10 cos(f_g, e) - 5
  // averaged over the target's words ("red", "chair"): the similarity prior.
  const GroundingNetConfig c = small_config();
  ASSERT_TRUE(c.query_selection);
  ASSERT_GT(c.similarity_channels, 0);
  GroundingNet net = make_net(c);
  torch::NoGradGuard no_grad;
  const GroundingScene s = random_scene(40, c.vl_dim, 7);
  const TokenBatch batch = net->tokenize({"the red chair next to the table"});
  const auto layers = net->forward(s, batch);
  const synth::SemanticTable table;
  const torch::Tensor unit = s.vl / s.vl.norm(2, 1, true);
  const torch::Tensor red = table.color_embedding("red"), chair = table.category_embedding("chair");
  const torch::Tensor expected =
      10.0 * 0.5 * (unit.matmul(red / red.norm()) + unit.matmul(chair / chair.norm())) - 5.0;
  ASSERT_TRUE(layers[0].selection_logits.defined());
  EXPECT_TRUE(torch::allclose(layers[0].selection_logits[0], expected, 1e-4, 1e-4));
  EXPECT_TRUE(layers.back().selection_logits.equal(layers[0].selection_logits));
}

TEST(GroundingNet, SpacedSelectionMatchesTheGreedyReference) {
  torch::manual_seed(8);
  const torch::Tensor coords = torch::rand({300, 3});
  const torch::Tensor scores = torch::randn({2, 300});
  const double spacing = 0.2;
  const torch::Tensor picked = select_spaced_vertices(scores, coords, 12, spacing);
  ASSERT_EQ(picked.sizes(), (std::vector<int64_t>{2, 12}));
  for (int64_t b = 0; b < 2; ++b) {
    // Reference: walk all vertices by descending score, keep the ones far
    // from every kept one.
    const torch::Tensor order = std::get<1>(scores[b].sort(0, true));
    std::vector<int64_t> kept;
    for (int64_t i = 0; i < 300 && kept.size() < 12; ++i) {
      const int64_t v = order[i].item<int64_t>();
      bool far = true;
      for (int64_t j : kept) far = far && (coords[v] - coords[j]).norm().item<double>() >= spacing;
      if (far) kept.push_back(v);
    }
    for (size_t k = 0; k < kept.size(); ++k) EXPECT_EQ(picked[b][int64_t(k)].item<int64_t>(), kept[k]) << b << " " << k;
  }
  // More vertices than candidates, the best ones clustered: the walk stops
  // at the max(64 m, 1024) best (the documented cap) and fills up from them.
  torch::Tensor many = torch::rand({3000, 3});
  torch::Tensor clustered = torch::randn({1, 3000});
  clustered.slice(1, 0, 1500).add_(10.0);
  many.slice(0, 0, 1500).mul_(0.001);  // the 1500 best within 2 mm
  const torch::Tensor capped = select_spaced_vertices(clustered, many, 12, spacing);
  const torch::Tensor best = std::get<1>(clustered[0].topk(1024));
  for (int64_t k = 0; k < 12; ++k) {
    EXPECT_TRUE(best.eq(capped[0][k]).any().item<bool>()) << k;
  }
  EXPECT_EQ(std::get<0>(at::_unique(capped[0])).size(0), 12);
  // Too few far-apart vertices: the best remaining ones fill up, no repeats.
  const torch::Tensor tight = select_spaced_vertices(scores, coords * 0.01, 12, spacing);
  EXPECT_EQ(std::get<0>(at::_unique(tight[0])).size(0), 12);
  EXPECT_EQ(tight[0][0].item<int64_t>(), scores[0].argmax().item<int64_t>());
}

TEST(GroundingNet, FewerVerticesThanQueriesFillUpWithLearnedQueries) {
  GroundingNetConfig c = small_config();
  c.queries = 12;
  GroundingNet net = make_net(c);
  const GroundingScene s = random_scene(5, c.vl_dim, 10);
  const TokenBatch batch = net->tokenize({"the red chair", "the biggest lamp"});
  const auto layers = net->forward(s, batch);
  EXPECT_EQ(layers.back().token_logits.sizes(), (std::vector<int64_t>{2, 12, batch.tokens.size(1)}));
  EXPECT_EQ(layers.back().mask_logits.sizes(), (std::vector<int64_t>{2, 12, 5}));
  EXPECT_TRUE(torch::isfinite(layers.back().mask_logits).all().item<bool>());
  const auto l = grounding_loss(layers, {target_for(s, batch.tokens.size(1), 1), target_for(s, batch.tokens.size(1), 1)},
                                ~batch.padding, {});
  EXPECT_TRUE(std::isfinite(l.total.item<double>()));
  l.total.backward();
}

TEST(GroundingNet, DecodedInputNeedsTheVlDecoderForGridFeatures) {
  GroundingNetConfig c = small_config();
  GroundingNet net = make_net(c);
  const GroundingScene grid_features = random_scene(30, 128, 9);
  EXPECT_THROW(net->input_scene(grid_features), Error);
  VlDecoder decoder{VlDecoderConfig()};
  const GroundingScene decoded = net->input_scene(grid_features, nullptr, decoder);
  ASSERT_EQ(decoded.vl.size(1), 768);
  torch::NoGradGuard no_grad;
  decoder->eval();
  const torch::Tensor direct = decoder->forward(grid_features.vl);
  EXPECT_TRUE(torch::allclose(decoded.vl, direct / direct.norm(2, 1, true), 1e-5, 1e-5));
  // Stored as float16 (the rooms of a training run), read back as float32.
  const GroundingScene half = decode_scene_features(grid_features, decoder, torch::kHalf);
  EXPECT_EQ(half.vl.scalar_type(), torch::kHalf);
  const GroundingScene read = subsample_scene(half, 1000, 0);
  EXPECT_EQ(read.vl.scalar_type(), torch::kFloat32);
  EXPECT_TRUE(torch::allclose(read.vl, decoded.vl, 1e-3, 1e-3));
  EXPECT_THROW(decode_scene_features(random_scene(30, 64, 9), decoder), Error);
}

// Box of the vertices 2, 5, 9 of a random lattice scene.
GroundingAnswer three_vertex_answer(const GroundingScene& s) {
  GroundingAnswer a;
  a.box = torch::tensor({9.0f, 9.0f, 9.0f, 10.0f, 10.0f, 10.0f});
  a.vertex_probability = torch::full({s.size()}, 0.2f);
  for (int64_t g : {2, 5, 9}) a.vertex_probability[g] = 0.9f;
  return a;
}

torch::Tensor extent(const torch::Tensor& points, float grow) {
  return torch::cat({std::get<0>(points.min(0)) - grow, std::get<0>(points.max(0)) + grow});
}

TEST(GroundingNet, MaskBoxIsTheMaskExtentOnTheSurfaceOrOnTheGrownLattice) {
  GroundingScene s = random_scene(40, 16, 11);
  s.surface = s.coords + torch::rand({40, 3}) * 0.04f;
  const GroundingAnswer a = three_vertex_answer(s);
  const torch::Tensor rows = torch::tensor({2, 5, 9}, torch::kInt64);
  EXPECT_TRUE(torch::allclose(mask_box(a, s, true), extent(s.surface.index_select(0, rows), 0.0f)));
  EXPECT_TRUE(torch::allclose(mask_box(a, s, false), extent(s.coords.index_select(0, rows), 0.05f)));
  // A cloud's rows are surface means: their extent, not grown.
  GroundingScene cloud = s;
  cloud.sdf = torch::Tensor();
  cloud.surface = torch::Tensor();
  EXPECT_TRUE(torch::allclose(mask_box(a, cloud, true), extent(s.coords.index_select(0, rows), 0.0f)));
  // No vertex above 0.5: the head's box.
  GroundingAnswer none = a;
  none.vertex_probability = torch::full({s.size()}, 0.4f);
  EXPECT_TRUE(torch::equal(mask_box(none, s, true), a.box));
  // The network's answer_box follows its config.
  GroundingNetConfig c = small_config();
  c.answer_box = "head";
  EXPECT_TRUE(torch::equal(make_net(c)->answer_box(a, s), a.box));
  c.answer_box = "mask";
  EXPECT_TRUE(torch::allclose(make_net(c)->answer_box(a, s), mask_box(a, s, true)));
  c.use_sdf = false;
  EXPECT_TRUE(torch::allclose(make_net(c)->answer_box(a, s), mask_box(a, s, false)));
  c.answer_box = "middle";
  EXPECT_THROW(c.validate("net"), Error);
}

TEST(GroundingNet, MaskBoxProjectsTheMaskedVerticesThroughTheFieldUnderNoGrad) {
  const test::Sphere sphere;
  SdfMap map = test::sphere_map(sphere);
  GroundingScene s = random_scene(40, 16, 12);
  const torch::Tensor centre = torch::tensor({sphere.center.x(), sphere.center.y(), sphere.center.z()}, torch::kFloat32);
  const torch::Tensor dir = torch::randn({40, 3});
  // Vertices within 4 cm of the sphere; no precomputed surface.
  s.coords = centre + dir / dir.norm(2, 1, true) * (float(sphere.radius) + (torch::rand({40, 1}) - 0.5f) * 0.08f);
  const GroundingAnswer a = three_vertex_answer(s);
  const torch::Tensor rows = torch::tensor({2, 5, 9}, torch::kInt64);
  torch::NoGradGuard no_grad;  // as at inference
  const torch::Tensor box = mask_box(a, s, true, &map.submaps[0].field);
  const torch::Tensor expected = extent(project_to_surface(map.submaps[0].field, s.coords.index_select(0, rows), 0.1), 0.0f);
  EXPECT_TRUE(torch::allclose(box, expected));
  EXPECT_FALSE(torch::allclose(box, extent(s.coords.index_select(0, rows), 0.0f)));
}

}  // namespace
}  // namespace higs
