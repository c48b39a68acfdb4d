#include "core/viz/line_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/base/error.h"
#include "core/io/image_write.h"

namespace higs {
namespace {

void put_text(cv::Mat& img, const std::string& text, cv::Point at, double scale = 0.45,
              cv::Scalar color = {30, 30, 30}) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), std::abs(v - std::round(v)) < 1e-9 ? "%.0f" : "%.2g", v);
  return b;
}

}  // namespace

cv::Mat render_line_plot(const std::vector<PlotSeries>& series, const LinePlotConfig& c) {
  const auto fx = [&c](double x) { return c.log1p_x ? std::log1p(std::max(x, 0.0)) : x; };
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  std::set<double> xticks;
  for (const auto& s : series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, fx(s.x[i])), x1 = std::max(x1, fx(s.x[i]));
      y0 = std::min(y0, s.y[i]), y1 = std::max(y1, s.y[i]);
      xticks.insert(s.x[i]);
    }
  }
  if (!std::isfinite(x0)) throw Error("line plot '" + c.title + "': no finite point to draw");
  if (c.y_max > c.y_min) y0 = c.y_min, y1 = c.y_max;
  if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;

  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 70, right = 170, top = 40, bottom = 60;
  const int pw = c.width - left - right, ph = c.height - top - bottom;
  const auto px = [&](double x) { return left + int(std::lround((fx(x) - x0) / (x1 - x0) * pw)); };
  const auto py = [&](double y) { return top + ph - int(std::lround((y - y0) / (y1 - y0) * ph)); };

  // Grid, axes and ticks.
  for (int k = 0; k <= 5; ++k) {
    const double y = y0 + (y1 - y0) * k / 5.0;
    cv::line(img, {left, py(y)}, {left + pw, py(y)}, {225, 225, 225}, 1);
    put_text(img, number(y), {8, py(y) + 4});
  }
  for (double x : xticks) {
    cv::line(img, {px(x), top}, {px(x), top + ph}, {235, 235, 235}, 1);
    put_text(img, number(x), {px(x) - 8, top + ph + 18});
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, {60, 60, 60}, 1);
  put_text(img, c.title, {left, 24}, 0.6);
  put_text(img, c.x_label + (c.log1p_x ? " (log scale)" : ""), {left + pw / 2 - 60, c.height - 18});
  put_text(img, c.y_label, {8, top - 10});

  // Series and legend.
  int legend_y = top + 10;
  for (const auto& s : series) {
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) pts.push_back({px(s.x[i]), py(s.y[i])});
    }
    if (pts.size() > 1) cv::polylines(img, pts, false, s.color_bgr, 2, cv::LINE_AA);
    for (const auto& p : pts) cv::circle(img, p, 4, s.color_bgr, cv::FILLED, cv::LINE_AA);
    cv::line(img, {left + pw + 15, legend_y}, {left + pw + 40, legend_y}, s.color_bgr, 2, cv::LINE_AA);
    put_text(img, s.name, {left + pw + 46, legend_y + 4});
    legend_y += 22;
  }
  return img;
}

void write_line_plot_png(const std::string& path, const std::vector<PlotSeries>& series,
                         const LinePlotConfig& config) {
  write_image(path, render_line_plot(series, config));
}

}  // namespace higs
