// Line plots: the picture has the requested size, draws the series' colour
// and refuses empty input.
#include "core/viz/line_plot.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/base/error.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(LinePlot, DrawsSeriesAndWritesPng) {
  PlotSeries a{"full", {0, 5, 10, 20, 100}, {60, 80, 88, 90, 92}, {0, 0, 255}};
  PlotSeries b{"no-e", {5, 10, 20, 100}, {40, 70, 85, 91}, {255, 0, 0}};
  LinePlotConfig c;
  c.title = "test";
  c.log1p_x = true;
  const cv::Mat img = render_line_plot({a, b}, c);
  EXPECT_EQ(img.cols, c.width);
  EXPECT_EQ(img.rows, c.height);
  int red = 0, blue = 0;
  for (int r = 0; r < img.rows; ++r) {
    for (int col = 0; col < img.cols; ++col) {
      const auto p = img.at<cv::Vec3b>(r, col);
      red += p[2] > 200 && p[0] < 60 && p[1] < 60;
      blue += p[0] > 200 && p[2] < 60 && p[1] < 60;
    }
  }
  EXPECT_GT(red, 100);
  EXPECT_GT(blue, 100);
  const std::string path = test::temp_dir("line_plot") + "/p.png";
  write_line_plot_png(path, {a}, c);
  EXPECT_EQ(cv::imread(path).cols, c.width);
  EXPECT_THROW(render_line_plot({PlotSeries{"empty", {}, {}}}, c), Error);
}

}  // namespace
}  // namespace higs
