// The VL decoder (shape, weight file), the VL field (query, observed cells)
// and VL grids in .higs maps: saved beside "sdf", loaded back bit-exact,
// moved with their submaps, refused with another VL decoder.
#include "models/fields/vl_field.h"

#include <gtest/gtest.h>

#include "core/base/error.h"
#include "core/map/map_file.h"
#include "models/fields/sdf_map_io.h"
#include "support/sdf_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

HierarchicalGrid allocated_vl_grid(const GridSpec& sdf_spec, const torch::Tensor& near) {
  GridSpec spec = sdf_spec;
  spec.levels = {{0.5, 64, true}, {0.1, 64, true}};
  HierarchicalGrid g(spec, GridInitConfig{"normal", 0.1, "normal", 0.1});
  g->allocate_near(near, 0.05);
  return g;
}

TEST(VlDecoder, MapsTheGridWidthToTheFeatureWidthAndRoundTripsItsFile) {
  torch::manual_seed(3);
  VlDecoder d;
  EXPECT_EQ(d->config().hidden_dims, (std::vector<int>{256, 256, 512, 512}));
  const auto x = torch::randn({7, 128});
  const auto y = d->forward(x);
  EXPECT_EQ(y.sizes(), (std::vector<int64_t>{7, 768}));
  const std::string dir = test::temp_dir("vl_decoder");
  save_vl_decoder(dir + "/d.pt", d);
  VlDecoder back = load_vl_decoder(dir + "/d.pt");
  EXPECT_TRUE(torch::equal(back->forward(x), y));
  EXPECT_EQ(module_content_hash(*back), module_content_hash(*d));
  EXPECT_THROW(d->forward(torch::zeros({2, 64})), c10::Error);
  EXPECT_FALSE(d->skip());
  // With the linear skip: one more (bias-free) map, saved and read back.
  VlDecoderConfig with_skip;
  with_skip.linear_skip = true;
  VlDecoder s(with_skip);
  ASSERT_TRUE(s->skip());
  EXPECT_FALSE(s->skip()->options.bias());
  torch::nn::Linear skip = s->skip();
  torch::Tensor mlp = x;
  for (size_t i = 0; i < s->layers().size(); ++i) {
    torch::nn::Linear layer = s->layers()[i];
    mlp = layer->forward(mlp);
    if (i + 1 < s->layers().size()) mlp = torch::relu(mlp);
  }
  EXPECT_TRUE(torch::allclose(s->forward(x), mlp + skip->forward(x), 1e-5, 1e-5));
  save_vl_decoder(dir + "/s.pt", s);
  VlDecoder s_back = load_vl_decoder(dir + "/s.pt");
  EXPECT_TRUE(s_back->config().linear_skip);
  EXPECT_TRUE(torch::equal(s_back->forward(x), s->forward(x)));
  VlDecoderConfig bad;
  bad.hidden_dims = {256, 0};
  try {
    bad.validate("vl_decoder");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("vl_decoder.hidden_dims[1]"), std::string::npos);
  }
}

TEST(VlField, DecodesInTheWorldFrameAndKnowsWhereItWasMapped) {
  const SdfMap m = test::random_map(true, test::tilted_pose(), 4);
  SdfField f = m.field();
  const auto near_submap = torch::tensor({{0.3f, 0.2f, 0.4f}, {0.6f, 0.5f, 0.4f}});
  HierarchicalGrid g = allocated_vl_grid(f->grid()->spec(), near_submap);
  VlField vl(g, VlDecoder(), f->T_world_submap());
  // World points of the submap points: the field equals decoder(grid(submap point)).
  const Eigen::Matrix4d T = f->T_world_submap();
  auto world = torch::empty({2, 3});
  for (int i = 0; i < 2; ++i) {
    Eigen::Vector4d p(near_submap[i][0].item<double>(), near_submap[i][1].item<double>(),
                      near_submap[i][2].item<double>(), 1.0);
    const Eigen::Vector4d w = T * p;
    for (int k = 0; k < 3; ++k) world[i][k] = float(w(k));
  }
  torch::NoGradGuard no_grad;
  const auto direct = vl->decoder()->forward(g->query(near_submap));
  EXPECT_TRUE(torch::allclose(vl->forward(world), direct, 1e-4, 1e-4));
  const auto unit = vl->features_no_grad(world);
  EXPECT_TRUE(torch::allclose(unit.norm(2, 1), torch::ones({2}), 1e-5, 1e-5));
  EXPECT_TRUE(vl->observed(world).all().item<bool>());
  const auto far = world + torch::tensor({0.0f, 0.0f, 5.0f});
  EXPECT_FALSE(vl->observed(far).any().item<bool>());
}

TEST(VlField, PcaColoursSeparateDifferentFeaturesAndSpanTheRange) {
  const SdfMap m = test::random_map(false, Eigen::Matrix4d::Identity(), 9);
  SdfField f = m.field();
  torch::manual_seed(4);
  const auto pts = torch::rand({400, 3}) * 0.8f;
  VlField vl(allocated_vl_grid(f->grid()->spec(), pts), VlDecoder());
  const auto c = vl_pca_colors(vl, pts, 300);
  ASSERT_EQ(c.sizes(), (std::vector<int64_t>{400, 3}));
  EXPECT_EQ(c.scalar_type(), torch::kUInt8);
  // Each channel uses most of [0, 255] (2-98 % percentile scaling).
  const auto cf = c.to(torch::kFloat32);
  EXPECT_GT((std::get<0>(cf.max(0)) - std::get<0>(cf.min(0))).min().item<double>(), 200.0);
  EXPECT_EQ(vl_pca_colors(vl, torch::zeros({0, 3})).size(0), 0);
}

TEST(VlField, MapsKeepTheirVlGridsThroughTheFileAndRefuseAnotherDecoder) {
  SdfMap m = test::random_map(false, Eigen::Matrix4d::Identity(), 5);
  SdfField f = m.field();
  m.submaps[0].vl = allocated_vl_grid(f->grid()->spec(), torch::tensor({{0.4f, 0.4f, 0.4f}}));
  torch::manual_seed(1);
  VlDecoder dec;
  m.vl_decoder_hash = module_content_hash(*dec);
  const std::string dir = test::temp_dir("vl_map");
  save_sdf_map(dir + "/m.higs", m);
  const HigsMap raw = load_map(dir + "/m.higs");
  ASSERT_EQ(raw.decoders.size(), 2u);
  EXPECT_EQ(raw.decoders[1].name, "vl");
  const SdfMap back = load_sdf_map(dir + "/m.higs", f->decoder());
  ASSERT_TRUE(back.has_vl());
  EXPECT_EQ(back.vl_decoder_hash, m.vl_decoder_hash);
  EXPECT_EQ(back.vl_grid_bytes(), m.vl_grid_bytes());
  for (int l = 0; l < 2; ++l) {
    EXPECT_TRUE(torch::equal(back.submaps[0].vl->level_features(l), m.submaps[0].vl->level_features(l)));
    EXPECT_TRUE(torch::equal(back.submaps[0].vl->level_index(l), m.submaps[0].vl->level_index(l)));
  }
  VlField vl = sdf_map_vl_field(back, dec, dir + "/m.higs");
  EXPECT_EQ(vl->grid()->num_feature_rows(1), m.submaps[0].vl->num_feature_rows(1));
  torch::manual_seed(2);
  VlDecoder other;
  try {
    sdf_map_vl_field(back, other, dir + "/m.higs");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("m.higs"), std::string::npos) << e.what();
  }
  // A map without VL grid says so.
  const SdfMap plain = test::random_map(false, Eigen::Matrix4d::Identity(), 6);
  EXPECT_FALSE(plain.has_vl());
  EXPECT_THROW(sdf_map_vl_field(plain, dec, "plain.higs"), Error);
}

}  // namespace
}  // namespace higs
