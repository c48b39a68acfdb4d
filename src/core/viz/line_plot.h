// Line charts as PNG pictures (benchmark curves such as F-score against
// epochs), drawn with OpenCV: axes with ticks at the data's x values, a grid,
// one coloured polyline with markers per series and a legend.
#pragma once
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace higs {

struct PlotSeries {
  std::string name;
  std::vector<double> x, y;  // same length; non-finite points are skipped
  cv::Scalar color_bgr{40, 40, 200};
};

struct LinePlotConfig {
  std::string title, x_label, y_label;
  int width = 720, height = 480;
  bool log1p_x = false;   // x drawn at log(1 + x): spreads 0, 5, 10, 20 apart from 100
  double y_min = 0, y_max = 0;  // y_min == y_max: from the data
};

// Draws the chart. Throws higs::Error when no series has a finite point.
cv::Mat render_line_plot(const std::vector<PlotSeries>& series, const LinePlotConfig& config);

// render_line_plot written as a PNG (atomically).
void write_line_plot_png(const std::string& path, const std::vector<PlotSeries>& series,
                         const LinePlotConfig& config);

}  // namespace higs
