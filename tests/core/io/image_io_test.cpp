#include "core/io/image_io.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "support/dataset_fixtures.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(ImageIo, DepthRoundTripIsExactToTheMillimetre) {
  const auto dir = test::temp_dir("img_depth");
  const auto d = test::fixture_depth(37, 23, 1);
  write_depth_png(dir + "/d.png", d, kDepthScaleMm);
  const auto back = read_depth_png(dir + "/d.png", kDepthScaleMm);
  ASSERT_EQ(back.sizes(), d.sizes());
  EXPECT_TRUE(torch::allclose(back, test::quantised(d, 1000.0), 0, 1e-6));
  EXPECT_LE((back - d).abs().max().item<float>(), 0.0005f + 1e-6f);
  EXPECT_TRUE(torch::equal(back == 0, d == 0));
}

TEST(ImageIo, DepthScalesOfTumAndReplica) {
  const auto dir = test::temp_dir("img_scale");
  const auto d = test::fixture_depth(16, 12, 2) * 0.5;  // <= 2.5 m fits 16 bits at 6553.5
  for (double s : {kDepthScaleTum, kDepthScaleReplica}) {
    write_depth_png(dir + "/d.png", d, s);
    const auto raw = cv::imread(dir + "/d.png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(raw.type(), CV_16UC1);
    EXPECT_EQ(raw.at<uint16_t>(3, 5), static_cast<uint16_t>(std::round(d[3][5].item<float>() * s)));
    EXPECT_TRUE(torch::allclose(read_depth_png(dir + "/d.png", s), test::quantised(d, s), 0, 1e-6));
  }
}

TEST(ImageIo, DepthInvalidValuesBecomeZero) {
  const auto dir = test::temp_dir("img_invalid");
  cv::Mat m(4, 5, CV_16UC1, cv::Scalar(1500));
  m.at<uint16_t>(1, 2) = 65535;
  m.at<uint16_t>(2, 3) = 0;
  cv::imwrite(dir + "/d.png", m);
  const auto d = read_depth_png(dir + "/d.png", 1000.0, 65535);
  EXPECT_FLOAT_EQ(d[1][2].item<float>(), 0.f);
  EXPECT_FLOAT_EQ(d[2][3].item<float>(), 0.f);
  EXPECT_FLOAT_EQ(d[0][0].item<float>(), 1.5f);
  // Without the invalid marker 65535 is a (far) distance.
  EXPECT_NEAR(read_depth_png(dir + "/d.png", 1000.0)[1][2].item<float>(), 65.535f, 1e-4);
  // Too far for 16 bits: written as invalid, not clamped.
  auto far = torch::full({2, 2}, 70.0f);
  write_depth_png(dir + "/far.png", far, 1000.0);
  EXPECT_EQ(read_depth_png(dir + "/far.png", 1000.0).abs().sum().item<float>(), 0.f);
}

TEST(ImageIo, RgbRoundTripKeepsRgbOrder) {
  const auto dir = test::temp_dir("img_rgb");
  auto rgb = torch::zeros({6, 8, 3}, torch::kUInt8);
  rgb.select(2, 0).fill_(255);  // pure red
  write_rgb(dir + "/c.png", rgb);
  const auto raw = cv::imread(dir + "/c.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 0)[2], 255);  // OpenCV stores BGR: red is channel 2
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 0)[0], 0);
  EXPECT_TRUE(torch::equal(read_rgb(dir + "/c.png"), rgb));

  const auto noise = test::fixture_rgb(20, 10, 3);
  write_rgb(dir + "/n.png", noise);
  EXPECT_TRUE(torch::equal(read_rgb(dir + "/n.png", 20, 10), noise));

  // JPEG is lossy; a flat colour survives within a few levels.
  auto flat = torch::empty({16, 16, 3}, torch::kUInt8);
  flat.select(2, 0).fill_(200);
  flat.select(2, 1).fill_(40);
  flat.select(2, 2).fill_(90);
  write_rgb(dir + "/f.jpg", flat);
  const auto jpg = read_rgb(dir + "/f.jpg");
  EXPECT_LE((jpg.to(torch::kInt32) - flat.to(torch::kInt32)).abs().max().item<int>(), 4);
}

TEST(ImageIo, GreyAndAlphaImagesBecomeRgb) {
  const auto dir = test::temp_dir("img_grey");
  cv::imwrite(dir + "/g.png", cv::Mat(3, 4, CV_8UC1, cv::Scalar(77)));
  const auto g = read_rgb(dir + "/g.png");
  EXPECT_EQ(g.sizes(), (std::vector<int64_t>{3, 4, 3}));
  EXPECT_EQ(g.min().item<int>(), 77);
  cv::imwrite(dir + "/a.png", cv::Mat(3, 4, CV_8UC4, cv::Scalar(10, 20, 30, 40)));  // B,G,R,A
  const auto a = read_rgb(dir + "/a.png");
  EXPECT_EQ(a[0][0][0].item<int>(), 30);
  EXPECT_EQ(a[0][0][2].item<int>(), 10);
}

TEST(ImageIo, InstanceMasksKeepNegativeIds) {
  const auto dir = test::temp_dir("img_inst");
  torch::manual_seed(0);
  auto inst = torch::randint(-4, 300, {9, 11}, torch::kInt32);
  inst[0][0] = -16;
  inst[0][1] = 65519;
  write_instance_png(dir + "/i.png", inst);
  const auto raw = cv::imread(dir + "/i.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<uint16_t>(0, 0), 0);
  EXPECT_TRUE(torch::equal(read_instance_png(dir + "/i.png"), inst));
  inst[0][0] = -17;
  test::expect_error([&] { write_instance_png(dir + "/bad.png", inst); }, {"bad.png", "-17"});
}

TEST(ImageIo, ResizeRgbToDepthGrid) {
  const auto big = test::fixture_rgb(40, 30, 4);
  const auto small = resize_rgb(big, 20, 15);
  EXPECT_EQ(small.sizes(), (std::vector<int64_t>{15, 20, 3}));
  // Area averaging: mean colour is preserved.
  EXPECT_NEAR(small.to(torch::kFloat).mean().item<float>(), big.to(torch::kFloat).mean().item<float>(), 1.0);
}

TEST(ImageIo, ErrorsNameTheFile) {
  const auto dir = test::temp_dir("img_err");
  test::expect_error([&] { read_depth_png(dir + "/missing.png", 1000.0); }, {"missing.png", "does not exist"});
  test::write_text(dir + "/junk.png", "this is not a png");
  test::expect_error([&] { read_rgb(dir + "/junk.png"); }, {"junk.png", "cannot decode"});
  cv::imwrite(dir + "/eight.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(3)));
  test::expect_error([&] { read_depth_png(dir + "/eight.png", 1000.0); }, {"eight.png", "8-bit", "16-bit"});
  cv::imwrite(dir + "/colour.png", cv::Mat(4, 4, CV_16UC3, cv::Scalar(3, 3, 3)));
  test::expect_error([&] { read_depth_png(dir + "/colour.png", 1000.0); }, {"colour.png", "3 channels"});
  test::expect_error([&] { read_rgb(dir + "/colour.png"); }, {"colour.png", "16-bit"});
  write_depth_png(dir + "/d.png", torch::ones({4, 6}), 1000.0);
  test::expect_error([&] { read_depth_png(dir + "/d.png", 1000.0, -1, 8, 4); }, {"d.png", "6x4", "expected 8x4"});
  test::expect_error([&] { read_instance_png(dir + "/colour.png"); }, {"colour.png", "channels"});
}

}  // namespace
}  // namespace higs
