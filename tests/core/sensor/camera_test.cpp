// Pinhole camera: construction, JSON, validation, and the unproject ->
// project round trip on a synthetic depth image.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/sensor/camera.h"
#include "core/base/error.h"

namespace higs {
namespace {

TEST(PinholeCamera, FromFovAndScaled) {
  const PinholeCamera c = PinholeCamera::from_fov(640, 480, 90.0);
  EXPECT_NEAR(c.fx, 320.0, 1e-9);
  EXPECT_DOUBLE_EQ(c.fx, c.fy);
  EXPECT_DOUBLE_EQ(c.cx, 319.5);
  EXPECT_DOUBLE_EQ(c.cy, 239.5);
  // Halving the image equals building the half-size camera directly.
  const PinholeCamera h = c.scaled(0.5);
  const PinholeCamera d = PinholeCamera::from_fov(320, 240, 90.0);
  EXPECT_EQ(h.width, 320);
  EXPECT_EQ(h.height, 240);
  EXPECT_NEAR(h.fx, d.fx, 1e-9);
  EXPECT_NEAR(h.cx, d.cx, 1e-9);
  EXPECT_NEAR(h.cy, d.cy, 1e-9);
  EXPECT_THROW(PinholeCamera::from_fov(0, 480, 60), Error);
  EXPECT_THROW(c.scaled(0.0), Error);
}

TEST(PinholeCamera, JsonRoundTripAndValidation) {
  PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = 50.5;
  c.fy = 51.0;
  c.cx = 31.2;
  c.cy = 23.7;
  const PinholeCamera r = PinholeCamera::from_json(c.to_json(), "camera");
  EXPECT_EQ(r.width, 64);
  EXPECT_EQ(r.height, 48);
  EXPECT_DOUBLE_EQ(r.fx, 50.5);
  EXPECT_DOUBLE_EQ(r.fy, 51.0);
  EXPECT_DOUBLE_EQ(r.cx, 31.2);
  EXPECT_DOUBLE_EQ(r.cy, 23.7);

  nlohmann::json j = c.to_json();
  j["fz"] = 1.0;
  EXPECT_THROW(PinholeCamera::from_json(j, "camera"), Error);
  j = c.to_json();
  j["fx"] = -3.0;
  try {
    PinholeCamera::from_json(j, "dataset.camera");
    FAIL() << "negative fx accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dataset.camera.fx"), std::string::npos) << e.what();
  }
  j = c.to_json();
  j["width"] = "wide";
  EXPECT_THROW(PinholeCamera::from_json(j, "camera"), Error);
}

TEST(PinholeCamera, UnprojectProjectRoundTrip) {
  PinholeCamera c = PinholeCamera::from_fov(40, 30, 70.0);
  c.fy = c.fx * 1.05;  // non-square pixels
  c.cx += 0.3;
  torch::manual_seed(3);
  torch::Tensor depth = 0.5 + 4.0 * torch::rand({30, 40});
  depth.masked_fill_(torch::rand({30, 40}) < 0.2, 0.0);  // dropouts
  depth[0][0] = std::nanf("");
  const int64_t n_valid = ((depth > 0) & torch::isfinite(depth)).sum().item<int64_t>();

  torch::Tensor pixels;
  const torch::Tensor pts = c.unproject(depth, &pixels);
  ASSERT_EQ(pts.sizes(), (std::vector<int64_t>{n_valid, 3}));
  ASSERT_EQ(pixels.sizes(), (std::vector<int64_t>{n_valid, 2}));
  EXPECT_EQ(pixels.scalar_type(), torch::kInt64);

  torch::Tensor z;
  const torch::Tensor uv = c.project(pts, &z);
  const torch::Tensor expected_uv =
      torch::stack({pixels.select(1, 1), pixels.select(1, 0)}, 1).to(torch::kFloat32);
  EXPECT_LT((uv - expected_uv).abs().max().item<float>(), 1e-3f);
  const torch::Tensor d = depth.index({pixels.select(1, 0), pixels.select(1, 1)});
  EXPECT_TRUE(torch::allclose(z, d));

  // point = depth * ray direction, pixel by pixel.
  const torch::Tensor dirs = c.ray_directions();
  ASSERT_EQ(dirs.sizes(), (std::vector<int64_t>{30, 40, 3}));
  const torch::Tensor from_rays =
      dirs.index({pixels.select(1, 0), pixels.select(1, 1)}) * d.unsqueeze(1);
  EXPECT_TRUE(torch::allclose(from_rays, pts, 1e-5, 1e-6));

  EXPECT_THROW(c.unproject(torch::ones({30, 41})), c10::Error);
  EXPECT_THROW(c.unproject(torch::ones({30, 40}, torch::kFloat64)), c10::Error);
}

TEST(PinholeCamera, ProjectsKnownPoint) {
  PinholeCamera c;
  c.width = 100;
  c.height = 80;
  c.fx = 100;
  c.fy = 120;
  c.cx = 49.5;
  c.cy = 39.5;
  const torch::Tensor p = torch::tensor({{1.0, -0.5, 2.0}}, torch::kFloat64);
  torch::Tensor z;
  const torch::Tensor uv = c.project(p, &z);
  EXPECT_EQ(uv.scalar_type(), torch::kFloat64);
  EXPECT_DOUBLE_EQ(uv[0][0].item<double>(), 99.5);
  EXPECT_DOUBLE_EQ(uv[0][1].item<double>(), 9.5);
  EXPECT_DOUBLE_EQ(z[0].item<double>(), 2.0);
}

}  // namespace
}  // namespace higs
