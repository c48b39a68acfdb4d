// SDF encoder: output shape and vertex layout, gradients, weight files, and
// the shared module-file errors (decoder files too).
#include "models/encoders/sdf_encoder.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "models/decoders/sdf_decoder.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(SdfEncoder, PredictsOneFeatureRowPerVertex) {
  torch::manual_seed(0);
  SdfEncoder e;
  const auto pooled = torch::randn({4, 5, 6, 7});
  const auto f = e->forward(pooled);
  EXPECT_EQ(f.sizes(), (std::vector<int64_t>{5 * 6 * 7, 4}));
  // Row x*Y*Z + y*Z + z belongs to vertex (x,y,z): an input that is zero
  // except near one vertex changes rows around that vertex only.
  auto a = torch::zeros({4, 5, 6, 7});
  auto b = a.clone();
  b.index_put_({0, 4, 5, 6}, 3.0);
  const auto d = (e->forward(b) - e->forward(a)).abs().sum(1).reshape({5, 6, 7});
  EXPECT_GT(d.index({4, 5, 6}).item<float>(), 0.0f);
  EXPECT_EQ(d.index({0, 0, 0}).item<float>(), 0.0f);  // beyond the 2-layer receptive field
  EXPECT_THROW(e->forward(torch::zeros({3, 2, 2, 2})), c10::Error);
}

TEST(SdfEncoder, GradientsReachEveryParameter) {
  torch::manual_seed(1);
  SdfEncoder e;
  e->forward(torch::randn({4, 4, 4, 4})).pow(2).sum().backward();
  for (const auto& p : e->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_TRUE(torch::isfinite(p.value().grad()).all().item<bool>()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
}

TEST(SdfEncoder, ConfigChecksKeysAndValues) {
  EXPECT_THROW(SdfEncoderConfig::from_json({{"kernel_size", 2}}, "enc"), Error);
  EXPECT_THROW(SdfEncoderConfig::from_json({{"hidden_layerz", 2}}, "enc"), Error);
  const SdfEncoderConfig c = SdfEncoderConfig::from_json({{"output_dim", 6}, {"cnn_channels", 4}}, "enc");
  EXPECT_EQ(SdfEncoderConfig::from_json(c.to_json(), "enc").to_json(), c.to_json());
}

TEST(SdfEncoder, WeightFilesRoundTripAndNameTheFileOnErrors) {
  const std::string dir = test::temp_dir("sdf_encoder_files");
  torch::manual_seed(2);
  SdfEncoderConfig c;
  c.output_dim = 6;
  SdfEncoder e(c);
  save_sdf_encoder(dir + "/e.pt", e);
  SdfEncoder back = load_sdf_encoder(dir + "/e.pt");
  EXPECT_EQ(back->config().output_dim, 6);
  const auto x = torch::randn({4, 3, 3, 3});
  EXPECT_TRUE(torch::equal(e->forward(x), back->forward(x)));

  SdfDecoder d;
  save_sdf_decoder(dir + "/d.pt", d);
  try {
    load_sdf_encoder(dir + "/d.pt");
    FAIL() << "a decoder file loaded as an encoder";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find(dir + "/d.pt"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("sdf_decoder"), std::string::npos) << err.what();
  }
  EXPECT_THROW(load_sdf_decoder(dir + "/e.pt"), Error);
  const std::string bytes = read_file(dir + "/e.pt");
  write_file_atomic(dir + "/cut.pt", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(load_sdf_encoder(dir + "/cut.pt"), Error);
  EXPECT_THROW(load_sdf_encoder(dir + "/missing.pt"), Error);
}

}  // namespace
}  // namespace higs
