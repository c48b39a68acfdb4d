// Pictures of a signed distance field: a horizontal slice at a fixed height
// with a diverging colour map, the way iSDF (Ortiz et al. 2022, Fig. 4) and
// the paper's Fig. 5 show SDF maps. Positive distances (free space) are blue,
// negative ones (inside surfaces) orange-red, both fading to white at the
// surface and saturating at `max_abs_m`; the zero level set is drawn as a
// black line and unobserved pixels are grey. A legend strip below the slice
// shows the colour scale and a metric scale bar.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <functional>
#include <string>

#include "core/base/point_function.h"

namespace higs {

// Pixel geometry of a slice: column c, row r has its centre at
// x = bounds_min.x + (c + 0.5) * pixel, y = bounds_max.y - (r + 0.5) * pixel
// (x to the right, y up, as a map seen from above).
struct SliceGrid {
  int width = 0;
  int height = 0;
  double x0_m = 0;    // bounds_min.x
  double y1_m = 0;    // bounds_max.y
  double pixel_m = 0;
  double z_m = 0;

  static SliceGrid make(const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max,
                        double z_m, double pixel_size_m);
  // -> [height * width, 3] float32 world points, row-major (row, column).
  torch::Tensor pixel_centres() const;
};

// sdf: [H,W] float32 metres, valid: [H,W] bool (undefined = all valid) ->
// CV_8UC3 BGR [H,W] (no legend). Non-finite values count as unobserved.
cv::Mat colorize_sdf_slice(const torch::Tensor& sdf, const torch::Tensor& valid,
                           double max_abs_m = 1.0);

// The colour of one SDF value (BGR), without the zero-crossing line.
cv::Vec3b sdf_color(float sdf, double max_abs_m);

// Evaluates the field on the slice at height z_m (in batches, no autograd)
// and returns the coloured slice (rows [0,H)) with the legend strip below
// it when the slice is at least 120 pixels wide. valid_fn may be empty.
cv::Mat render_sdf_slice(const PointFunction& sdf_fn, const Eigen::Vector3d& bounds_min,
                         const Eigen::Vector3d& bounds_max, double z_m, double pixel_size_m,
                         const PointFunction& valid_fn = {}, double max_abs_m = 1.0);

// render_sdf_slice written as a PNG (atomically). Throws higs::Error.
void write_sdf_slice_png(const std::string& path, const PointFunction& sdf_fn,
                         const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max,
                         double z_m, double pixel_size_m, const PointFunction& valid_fn = {},
                         double max_abs_m = 1.0);

}  // namespace higs
