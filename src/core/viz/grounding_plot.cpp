#include "core/viz/grounding_plot.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/io/image_write.h"

namespace higs {

cv::Mat render_grounding_plot(const std::vector<Eigen::Vector3f>& pts, const std::vector<float>& scores,
                              const std::vector<GroundingPlotBox>& predicted,
                              const std::optional<GroundingPlotBox>& truth, const GroundingPlotConfig& c) {
  if (pts.empty() || pts.size() != scores.size()) {
    throw Error("grounding plot: " + std::to_string(pts.size()) + " points and " + std::to_string(scores.size()) +
                " scores");
  }
  Eigen::Vector3f lo = pts[0], hi = pts[0];
  float smin = scores[0], smax = scores[0];
  for (size_t i = 0; i < pts.size(); ++i) {
    lo = lo.cwiseMin(pts[i]);
    hi = hi.cwiseMax(pts[i]);
    smin = std::min(smin, scores[i]);
    smax = std::max(smax, scores[i]);
  }
  const int margin = 20, title_h = c.title.empty() ? 0 : 28;
  const double extent = std::max({double(hi.x() - lo.x()), double(hi.y() - lo.y()), 1e-3});
  const double scale = double(c.max_side_px - 2 * margin) / extent;  // px per metre
  const int w = int(std::ceil((hi.x() - lo.x()) * scale)) + 2 * margin;
  const int h = int(std::ceil((hi.y() - lo.y()) * scale)) + 2 * margin + title_h;
  auto to_px = [&](double x, double y) {
    return cv::Point(int(std::lround(margin + (x - lo.x()) * scale)),
                     int(std::lround(h - margin - (y - lo.y()) * scale)));
  };
  // Highest point per pixel; its score gives the colour.
  cv::Mat top(h, w, CV_32F, cv::Scalar(-std::numeric_limits<float>::infinity()));
  cv::Mat value(h, w, CV_8U, cv::Scalar(0));
  cv::Mat hit(h, w, CV_8U, cv::Scalar(0));
  const int r = std::max(1, int(std::lround(0.02 * scale)));
  const float range = std::max(smax - smin, 1e-6f);
  for (size_t i = 0; i < pts.size(); ++i) {
    const cv::Point p = to_px(pts[i].x(), pts[i].y());
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const int x = p.x + dx, y = p.y + dy;
        if (x < 0 || y < 0 || x >= w || y >= h || top.at<float>(y, x) >= pts[i].z()) continue;
        top.at<float>(y, x) = pts[i].z();
        value.at<uint8_t>(y, x) = uint8_t(std::lround(255.0f * (scores[i] - smin) / range));
        hit.at<uint8_t>(y, x) = 255;
      }
    }
  }
  cv::Mat colour;
  cv::applyColorMap(value, colour, cv::COLORMAP_VIRIDIS);
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  colour.copyTo(img, hit);
  auto draw = [&](const GroundingPlotBox& b, const cv::Scalar& bgr, int thickness) {
    cv::rectangle(img, to_px(b.min.x(), b.max.y()), to_px(b.max.x(), b.min.y()), bgr, thickness);
  };
  for (size_t k = predicted.size(); k-- > 0;) draw(predicted[k], cv::Scalar(40, 40, 230), k == 0 ? 3 : 1);
  if (truth) draw(*truth, cv::Scalar(40, 200, 40), 2);
  if (!c.title.empty()) {
    cv::putText(img, c.title, cv::Point(margin, 20), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
  }
  return img;
}

void write_grounding_plot_png(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                              const std::vector<float>& scores, const std::vector<GroundingPlotBox>& predicted,
                              const std::optional<GroundingPlotBox>& truth, const GroundingPlotConfig& config) {
  write_image(path, render_grounding_plot(points, scores, predicted, truth, config));
}

}  // namespace higs
