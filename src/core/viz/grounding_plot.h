// Top view (x, y) of a grounding result as a PNG picture (OpenCV): surface
// points coloured by their similarity to the query (the highest point of each
// pixel wins, so tops of objects show), the predicted boxes outlined (best
// thick), and the ground-truth box in another colour when known.
#pragma once
#include <opencv2/core.hpp>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace higs {

struct GroundingPlotBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
};

struct GroundingPlotConfig {
  std::string title;
  int max_side_px = 720;
};

// points [N] (world), scores [N] (cosine similarity). Scores are mapped to
// colours over [min score, max score]. Throws higs::Error when empty or when
// the sizes differ.
cv::Mat render_grounding_plot(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& scores,
                              const std::vector<GroundingPlotBox>& predicted,
                              const std::optional<GroundingPlotBox>& truth, const GroundingPlotConfig& config);

void write_grounding_plot_png(const std::string& path, const std::vector<Eigen::Vector3f>& points,
                              const std::vector<float>& scores, const std::vector<GroundingPlotBox>& predicted,
                              const std::optional<GroundingPlotBox>& truth, const GroundingPlotConfig& config);

}  // namespace higs
