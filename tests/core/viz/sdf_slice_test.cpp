#include "core/viz/sdf_slice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "core/base/error.h"
#include "support/test_util.h"

namespace higs {
namespace {

constexpr double kRadius = 1.0;
constexpr double kPixel = 0.02;
const Eigen::Vector3d kMin(-2.0, -2.0, -1.0), kMax(2.0, 2.0, 1.0);

torch::Tensor sphere(const torch::Tensor& p) { return p.norm(2, 1) - static_cast<float>(kRadius); }

bool is_black(const cv::Vec3b& c) { return c[0] == 0 && c[1] == 0 && c[2] == 0; }

// Radius (metres, in the slice plane) of the centre of pixel (r, c).
double pixel_radius(int r, int c) {
  const double x = kMin.x() + (c + 0.5) * kPixel, y = kMax.y() - (r + 0.5) * kPixel;
  return std::hypot(x, y);
}

// Checks that the black pixels form the ring of radius `ring_m`.
void expect_ring(const cv::Mat& img, int rows, double ring_m) {
  int black = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      if (!is_black(img.at<cv::Vec3b>(r, c))) continue;
      ++black;
      EXPECT_NEAR(pixel_radius(r, c), ring_m, 1.0 * kPixel) << "pixel " << r << "," << c;
    }
  }
  // A closed one-pixel ring has at least the circumference / pixel pixels.
  EXPECT_GT(black, static_cast<int>(2 * M_PI * ring_m / kPixel * 0.8));
  EXPECT_LT(black, static_cast<int>(2 * M_PI * ring_m / kPixel * 1.6));
}

TEST(SdfSlice, SphereRingAtTheRadiusWithDivergingColours) {
  const cv::Mat img = render_sdf_slice(sphere, kMin, kMax, 0.0, kPixel);
  ASSERT_EQ(img.cols, 200);
  ASSERT_GT(img.rows, 200);  // the legend strip below
  expect_ring(img, 200, kRadius);
  // Centre: inside (sdf = -1), saturated negative colour (red dominant).
  const cv::Vec3b centre = img.at<cv::Vec3b>(100, 100);
  EXPECT_GT(centre[2], centre[0] + 100);
  // Corner: sdf = 1.8 > max_abs, saturated positive colour (blue dominant).
  const cv::Vec3b corner = img.at<cv::Vec3b>(0, 0);
  EXPECT_GT(corner[0], corner[2] + 100);
  EXPECT_EQ(corner, sdf_color(1.8f, 1.0));
  // Close to the surface outside the ring: almost white.
  const cv::Vec3b near = img.at<cv::Vec3b>(100, 100 + 53);  // r ~ 1.07 m
  EXPECT_GT(near[0], 230);
  EXPECT_GT(near[2], 200);
  // Graded: colour saturation grows with distance.
  EXPECT_LT(sdf_color(0.2f, 1.0)[2], sdf_color(0.1f, 1.0)[2]);
  EXPECT_LT(sdf_color(-0.2f, 1.0)[0], sdf_color(-0.1f, 1.0)[0]);
}

TEST(SdfSlice, HeightSelectsTheCircleAndUnobservedIsGrey) {
  // At z = 0.6 the sphere's section has radius 0.8.
  const PointFunction valid = [](const torch::Tensor& p) { return p.select(1, 0) < 1.5f; };
  const cv::Mat img = render_sdf_slice(sphere, kMin, kMax, 0.6, kPixel, valid, 0.5);
  expect_ring(img, 200, 0.8);
  EXPECT_EQ(img.at<cv::Vec3b>(100, 199), cv::Vec3b(160, 160, 160));  // x ~ 1.99
  EXPECT_NE(img.at<cv::Vec3b>(100, 170), cv::Vec3b(160, 160, 160));  // x ~ 1.41
}

TEST(SdfSlice, ColorizeMarksNonFiniteAsUnobserved) {
  torch::Tensor sdf = torch::full({4, 5}, 0.5f);
  sdf[1][2] = NAN;
  const cv::Mat img = colorize_sdf_slice(sdf, torch::Tensor(), 1.0);
  EXPECT_EQ(img.at<cv::Vec3b>(1, 2), cv::Vec3b(160, 160, 160));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), sdf_color(0.5f, 1.0));
}

TEST(SdfSlice, WritesAPngAndRejectsBadArguments) {
  const std::string dir = test::temp_dir("sdf_slice");
  const std::string path = dir + "/slice.png";
  write_sdf_slice_png(path, sphere, kMin, kMax, 0.0, 0.05);
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.cols, 80);
  EXPECT_THROW(write_sdf_slice_png(path, sphere, kMin, kMax, 0.0, 0.0), Error);
  EXPECT_THROW(write_sdf_slice_png(path, sphere, kMax, kMin, 0.0, 0.05), Error);
  const PointFunction wrong = [](const torch::Tensor& p) { return torch::zeros({3}); };
  EXPECT_THROW(write_sdf_slice_png(path, wrong, kMin, kMax, 0.0, 0.05), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace higs
