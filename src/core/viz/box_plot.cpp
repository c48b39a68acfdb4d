#include "core/viz/box_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/base/error.h"
#include "core/io/image_write.h"

namespace higs {
namespace {

void box_text(cv::Mat& img, const std::string& text, cv::Point at, double scale = 0.45) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, {30, 30, 30}, 1, cv::LINE_AA);
}

std::string box_number(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.3g", v);
  return b;
}

double quantile(const std::vector<double>& sorted, double q) {
  const double pos = q * double(sorted.size() - 1);
  const size_t i = size_t(std::floor(pos));
  const size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (pos - double(i)) * (sorted[j] - sorted[i]);
}

}  // namespace

BoxStats box_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  BoxStats s;
  s.n = int(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.q1 = quantile(v, 0.25);
  s.median = quantile(v, 0.5);
  s.q3 = quantile(v, 0.75);
  const double lo = s.q1 - 1.5 * (s.q3 - s.q1), hi = s.q3 + 1.5 * (s.q3 - s.q1);
  s.whisker_low = *std::find_if(v.begin(), v.end(), [lo](double x) { return x >= lo; });
  s.whisker_high = *std::find_if(v.rbegin(), v.rend(), [hi](double x) { return x <= hi; });
  return s;
}

cv::Mat render_box_plot(const std::vector<BoxSeries>& series, const BoxPlotConfig& c) {
  const size_t G = c.group_labels.size();
  double y1 = 0;
  bool any = false;
  for (const auto& s : series) {
    if (s.groups.size() != G) {
      throw Error("box plot '" + c.title + "': series '" + s.name + "' has " + std::to_string(s.groups.size()) +
                  " groups, the plot " + std::to_string(G) + " labels");
    }
    for (const auto& g : s.groups) {
      for (double x : g) {
        if (std::isfinite(x)) any = true, y1 = std::max(y1, x);
      }
    }
  }
  if (!any) throw Error("box plot '" + c.title + "': no finite sample to draw");
  if (c.y_max > 0) y1 = c.y_max;
  if (y1 <= 0) y1 = 1;

  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 70, right = 190, top = 40, bottom = 55;
  const int pw = c.width - left - right, ph = c.height - top - bottom;
  const auto py = [&](double y) { return top + ph - int(std::lround(std::min(y, y1) / y1 * ph)); };
  for (int k = 0; k <= 5; ++k) {
    const double y = y1 * k / 5.0;
    cv::line(img, {left, py(y)}, {left + pw, py(y)}, {225, 225, 225}, 1);
    box_text(img, box_number(y), {8, py(y) + 4});
  }
  cv::rectangle(img, {left, top}, {left + pw, top + ph}, {60, 60, 60}, 1);
  box_text(img, c.title, {left, 24}, 0.6);
  box_text(img, c.x_label, {left + pw / 2 - 60, c.height - 14});
  box_text(img, c.y_label, {8, top - 10});

  const double group_w = double(pw) / double(std::max<size_t>(G, 1));
  const double box_w = 0.8 * group_w / double(std::max<size_t>(series.size(), 1));
  for (size_t g = 0; g < G; ++g) {
    const int gx = left + int(std::lround(group_w * (double(g) + 0.5)));
    box_text(img, c.group_labels[g], {gx - 30, top + ph + 20});
    if (g > 0) {
      const int sep = left + int(std::lround(group_w * double(g)));
      cv::line(img, {sep, top}, {sep, top + ph}, {235, 235, 235}, 1);
    }
    for (size_t si = 0; si < series.size(); ++si) {
      const auto& samples = series[si].groups[g];
      const BoxStats st = box_stats(samples);
      if (st.n == 0) continue;
      const cv::Scalar col = series[si].color_bgr;
      const double cx = left + group_w * double(g) + 0.1 * group_w + box_w * (double(si) + 0.5);
      const int x0 = int(std::lround(cx - 0.35 * box_w)), x1 = int(std::lround(cx + 0.35 * box_w));
      const int xc = int(std::lround(cx));
      cv::line(img, {xc, py(st.whisker_low)}, {xc, py(st.q1)}, col, 1, cv::LINE_AA);
      cv::line(img, {xc, py(st.q3)}, {xc, py(st.whisker_high)}, col, 1, cv::LINE_AA);
      cv::rectangle(img, {x0, py(st.q3)}, {x1, py(st.q1)}, col, 2, cv::LINE_AA);
      cv::line(img, {x0, py(st.median)}, {x1, py(st.median)}, col, 3, cv::LINE_AA);
      for (double v : samples) {
        if (!std::isfinite(v) || (v >= st.whisker_low && v <= st.whisker_high)) continue;
        if (v > y1) {
          const std::vector<cv::Point> tri{{xc - 4, top + 8}, {xc + 4, top + 8}, {xc, top + 1}};
          cv::fillConvexPoly(img, tri, col, cv::LINE_AA);
        } else {
          cv::circle(img, {xc, py(v)}, 2, col, cv::FILLED, cv::LINE_AA);
        }
      }
    }
  }
  int legend_y = top + 10;
  for (const auto& s : series) {
    cv::rectangle(img, {left + pw + 15, legend_y - 6}, {left + pw + 35, legend_y + 6}, s.color_bgr, cv::FILLED);
    box_text(img, s.name, {left + pw + 42, legend_y + 5});
    legend_y += 22;
  }
  return img;
}

void write_box_plots_png(const std::string& path, const std::vector<cv::Mat>& panels) {
  if (panels.empty()) throw Error("write_box_plots_png: no panel for '" + path + "'");
  int w = 0;
  for (const auto& p : panels) w = std::max(w, p.cols);
  std::vector<cv::Mat> padded;
  for (const auto& p : panels) {
    cv::Mat q(p.rows, w, CV_8UC3, cv::Scalar(255, 255, 255));
    p.copyTo(q(cv::Rect(0, 0, p.cols, p.rows)));
    padded.push_back(q);
  }
  cv::Mat all;
  cv::vconcat(padded, all);
  write_image(path, all);
}

}  // namespace higs
