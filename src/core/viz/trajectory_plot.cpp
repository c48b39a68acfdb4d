#include "core/viz/trajectory_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/io/image_write.h"

namespace higs {
namespace {

void plot_text(cv::Mat& img, const std::string& text, cv::Point at, double scale = 0.45,
               cv::Scalar color = {30, 30, 30}) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat render_trajectory_plot(const std::vector<TrajectoryPlotSeries>& series,
                               const std::vector<TrajectoryPlotOutline>& outlines,
                               const TrajectoryPlotConfig& c) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  auto extend = [&](const Eigen::Vector3d& p) {
    if (!p.allFinite()) return;
    x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
  };
  bool any = false;
  for (const auto& s : series) {
    for (const auto& p : s.positions) extend(p), any = any || p.allFinite();
  }
  if (!any) throw Error("trajectory plot '" + c.title + "': no position to draw");
  for (const auto& o : outlines) for (const auto& p : o.points) extend(p);
  const double span = std::max({x1 - x0, y1 - y0, 1.0});
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const int margin = 50, legend = 40;
  const int side = std::min(c.width, c.height - legend) - 2 * margin;
  const double scale = side / (1.1 * span);  // pixels per metre, equal on both axes
  const auto px = [&](const Eigen::Vector3d& p) {
    return cv::Point(int(std::lround(c.width / 2.0 + (p.x() - cx) * scale)),
                     int(std::lround(legend + margin + side / 2.0 - (p.y() - cy) * scale)));
  };
  cv::Mat img(c.height, c.width, CV_8UC3, cv::Scalar(255, 255, 255));
  for (const auto& o : outlines) {
    std::vector<cv::Point> pts, hull;
    for (const auto& p : o.points) if (p.allFinite()) pts.push_back(px(p));
    if (pts.size() < 3) continue;
    cv::convexHull(pts, hull);
    cv::polylines(img, hull, true, o.color_bgr, 1, cv::LINE_AA);
  }
  int legend_x = margin;
  for (const auto& s : series) {
    std::vector<cv::Point> pts;
    for (const auto& p : s.positions) if (p.allFinite()) pts.push_back(px(p));
    if (pts.size() > 1) cv::polylines(img, pts, false, s.color_bgr, 2, cv::LINE_AA);
    if (!pts.empty()) cv::circle(img, pts.front(), 4, s.color_bgr, cv::FILLED, cv::LINE_AA);
    cv::line(img, {legend_x, 40}, {legend_x + 25, 40}, s.color_bgr, 2, cv::LINE_AA);
    plot_text(img, s.name, {legend_x + 30, 44});
    legend_x += 40 + int(9 * s.name.size());
  }
  // 1 m scale bar, bottom left.
  const cv::Point a(margin, c.height - 25), b(margin + int(std::lround(scale)), c.height - 25);
  cv::line(img, a, b, {0, 0, 0}, 2);
  cv::line(img, {a.x, a.y - 5}, {a.x, a.y + 5}, {0, 0, 0}, 2);
  cv::line(img, {b.x, b.y - 5}, {b.x, b.y + 5}, {0, 0, 0}, 2);
  plot_text(img, "1 m", {b.x + 8, b.y + 5});
  plot_text(img, c.title, {margin, 20}, 0.55);
  return img;
}

void write_trajectory_plot_png(const std::string& path, const std::vector<TrajectoryPlotSeries>& series,
                               const std::vector<TrajectoryPlotOutline>& outlines,
                               const TrajectoryPlotConfig& config) {
  write_image(path, render_trajectory_plot(series, outlines, config));
}

}  // namespace higs
