// Box plots: quartiles and whiskers follow Tukey's rule, the picture has the
// requested size and draws each series' colour, bad input is refused.
#include "core/viz/box_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/base/error.h"
#include "support/test_util.h"

namespace higs {
namespace {

TEST(BoxPlot, StatsFollowTukeysRule) {
  const BoxStats s = box_stats({1, 2, 3, 4, 5, 6, 7, 8, 9, 100, NAN});
  EXPECT_EQ(s.n, 10);
  EXPECT_DOUBLE_EQ(s.median, 5.5);
  EXPECT_DOUBLE_EQ(s.q1, 3.25);
  EXPECT_DOUBLE_EQ(s.q3, 7.75);
  EXPECT_DOUBLE_EQ(s.whisker_low, 1);
  EXPECT_DOUBLE_EQ(s.whisker_high, 9);  // 100 lies beyond q3 + 1.5 IQR = 14.5
  EXPECT_EQ(box_stats({}).n, 0);
}

TEST(BoxPlot, DrawsSeriesAndWritesPng) {
  BoxSeries a{"full", {{0.1, 0.2, 0.3, 0.25}, {0.5, 0.7, 0.6, 9.0}}, {0, 0, 255}};
  BoxSeries b{"icp", {{0.4, 0.5, 0.45, 0.6}, {1.0, 2.0, 1.5, 1.2}}, {255, 0, 0}};
  BoxPlotConfig c;
  c.title = "test";
  c.group_labels = {"1 deg", "5 deg"};
  c.y_max = 3.0;
  const cv::Mat img = render_box_plot({a, b}, c);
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
  const std::string path = test::temp_dir("box_plot") + "/p.png";
  write_box_plots_png(path, {img, img});
  EXPECT_EQ(cv::imread(path).rows, 2 * c.height);
  BoxSeries wrong{"bad", {{1.0}}, {0, 0, 0}};
  EXPECT_THROW(render_box_plot({wrong}, c), Error);
  BoxSeries empty{"empty", {{}, {}}, {0, 0, 0}};
  EXPECT_THROW(render_box_plot({empty}, c), Error);
}

}  // namespace
}  // namespace higs
