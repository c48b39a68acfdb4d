// Top view (x, y) of trajectories as a PNG picture, drawn with OpenCV at an
// equal scale on both axes: one polyline per trajectory, optional outlines
// (e.g. submap boxes projected onto the ground plane), a legend and a 1 m
// scale bar.
#pragma once
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <string>
#include <vector>

namespace higs {

struct TrajectoryPlotSeries {
  std::string name;
  std::vector<Eigen::Vector3d> positions;  // world frame; x right, y up in the picture
  cv::Scalar color_bgr{40, 40, 200};
};

struct TrajectoryPlotOutline {
  std::vector<Eigen::Vector3d> points;  // drawn as their convex hull in x, y
  cv::Scalar color_bgr{170, 170, 170};
};

struct TrajectoryPlotConfig {
  std::string title;
  int width = 720, height = 720;
};

// Throws higs::Error when no series has a position.
cv::Mat render_trajectory_plot(const std::vector<TrajectoryPlotSeries>& series,
                               const std::vector<TrajectoryPlotOutline>& outlines,
                               const TrajectoryPlotConfig& config);

void write_trajectory_plot_png(const std::string& path, const std::vector<TrajectoryPlotSeries>& series,
                               const std::vector<TrajectoryPlotOutline>& outlines,
                               const TrajectoryPlotConfig& config);

}  // namespace higs
