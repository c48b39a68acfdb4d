// Grouped box plots as PNG pictures (benchmark error distributions such as
// alignment error against initial error), drawn with OpenCV: one group of
// boxes per x label, one box per series in its colour. A box spans the
// quartiles with a line at the median; whiskers reach the farthest samples
// within 1.5 IQR of the box (Tukey); samples beyond are drawn as dots, and
// those above the y range as triangles on the top edge.
#pragma once
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace higs {

struct BoxSeries {
  std::string name;
  std::vector<std::vector<double>> groups;  // samples per group (non-finite ones skipped)
  cv::Scalar color_bgr{40, 40, 200};
};

struct BoxPlotConfig {
  std::string title, x_label, y_label;
  std::vector<std::string> group_labels;  // one per group
  int width = 960, height = 400;
  double y_max = 0;  // > 0: the top of the y axis (samples above are clipped), else from the data
};

// The quartiles (linear interpolation between order statistics) of `v`.
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, whisker_low = 0, whisker_high = 0;
  int n = 0;
};
BoxStats box_stats(std::vector<double> v);

// Throws higs::Error when no group holds a finite sample or the label count
// differs from the groups'.
cv::Mat render_box_plot(const std::vector<BoxSeries>& series, const BoxPlotConfig& config);

// Several plots stacked top to bottom in one PNG (atomic write).
void write_box_plots_png(const std::string& path, const std::vector<cv::Mat>& panels);

}  // namespace higs
