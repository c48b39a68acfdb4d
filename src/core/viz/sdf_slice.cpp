#include "core/viz/sdf_slice.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/base/error.h"
#include "core/io/image_write.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

constexpr int64_t kChunkPoints = int64_t{1} << 18;  // points per field batch
constexpr int kLegendHeight = 40;
constexpr int kLegendMinWidth = 120;

// End colours of the diverging map (BGR); white sits at zero distance.
const cv::Vec3f kPositive(172.f, 102.f, 33.f);  // blue: free space
const cv::Vec3f kNegative(40.f, 60.f, 202.f);   // orange-red: behind surfaces
const cv::Vec3b kUnobserved(160, 160, 160);
const cv::Vec3b kZeroLine(0, 0, 0);

// Calls `fn` in batches over the rows of `points` and returns [N] on the CPU.
torch::Tensor eval_batched(const PointFunction& fn, const torch::Tensor& points,
                           torch::ScalarType dtype, const char* what) {
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < points.size(0); s += kChunkPoints) {
    const torch::Tensor chunk = points.slice(0, s, std::min(points.size(0), s + kChunkPoints));
    torch::Tensor out = fn(chunk).reshape({-1});
    if (out.size(0) != chunk.size(0)) {
      throw Error(std::string("SDF slice: ") + what + " returned " + shape_string(out) +
                  " for " + std::to_string(chunk.size(0)) + " points");
    }
    parts.push_back(out.to(torch::kCPU, dtype));
  }
  return torch::cat(parts).contiguous();
}

// A length for the scale bar: 1, 2 or 5 times a power of ten, at most `max_m`.
double nice_length(double max_m) {
  const double p = std::pow(10.0, std::floor(std::log10(max_m)));
  for (double f : {5.0, 2.0, 1.0}) {
    if (f * p <= max_m) return f * p;
  }
  return p;
}

std::string format_m(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), v >= 1.0 || v == 0.0 ? "%.0f m" : "%.2g m", v);
  return buf;
}

// Colour bar over [-max_abs, +max_abs] and a metric scale bar, below the slice.
void draw_legend(cv::Mat& img, int slice_rows, double max_abs_m, double pixel_m) {
  const int w = img.cols, y0 = slice_rows + 6;
  const int bar_w = std::min(w / 2, 240), bar_x = 8;
  for (int i = 0; i < bar_w; ++i) {
    const float s = static_cast<float>((2.0 * (i + 0.5) / bar_w - 1.0) * max_abs_m);
    cv::line(img, {bar_x + i, y0}, {bar_x + i, y0 + 10}, cv::Scalar(sdf_color(s, max_abs_m)));
  }
  cv::line(img, {bar_x + bar_w / 2, y0 - 2}, {bar_x + bar_w / 2, y0 + 12}, cv::Scalar(0, 0, 0));
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar ink(0, 0, 0);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "-%.2g", max_abs_m);
  cv::putText(img, buf, {bar_x, y0 + 26}, font, 0.35, ink, 1, cv::LINE_AA);
  cv::putText(img, "0", {bar_x + bar_w / 2 - 3, y0 + 26}, font, 0.35, ink, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof(buf), "+%.2g m", max_abs_m);
  cv::putText(img, buf, {bar_x + bar_w - 30, y0 + 26}, font, 0.35, ink, 1, cv::LINE_AA);
  // Scale bar: at most a quarter of the width.
  const double len_m = nice_length(0.25 * w * pixel_m);
  const int len_px = static_cast<int>(std::lround(len_m / pixel_m));
  const int sx = w - 8 - len_px;
  if (sx <= bar_x + bar_w + 8) return;
  cv::line(img, {sx, y0 + 5}, {sx + len_px, y0 + 5}, ink, 2);
  cv::line(img, {sx, y0}, {sx, y0 + 10}, ink, 1);
  cv::line(img, {sx + len_px, y0}, {sx + len_px, y0 + 10}, ink, 1);
  cv::putText(img, format_m(len_m), {sx, y0 + 26}, font, 0.35, ink, 1, cv::LINE_AA);
}

}  // namespace

SliceGrid SliceGrid::make(const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max,
                          double z_m, double pixel_size_m) {
  if (!(pixel_size_m > 0) || !std::isfinite(pixel_size_m)) {
    throw Error("SDF slice: pixel size must be positive (got " + std::to_string(pixel_size_m) + ")");
  }
  const Eigen::Vector3d extent = bounds_max - bounds_min;
  if (!(extent.x() > 0 && extent.y() > 0) || !extent.allFinite()) {
    throw Error("SDF slice: bounds must have a positive x and y extent");
  }
  SliceGrid g;
  g.width = static_cast<int>(std::ceil(extent.x() / pixel_size_m - 1e-9));
  g.height = static_cast<int>(std::ceil(extent.y() / pixel_size_m - 1e-9));
  if (static_cast<int64_t>(g.width) * g.height > (int64_t{1} << 26)) {
    throw Error("SDF slice: " + std::to_string(g.width) + " x " + std::to_string(g.height) +
                " pixels is too large; use a larger pixel size");
  }
  g.x0_m = bounds_min.x();
  g.y1_m = bounds_max.y();
  g.pixel_m = pixel_size_m;
  g.z_m = z_m;
  return g;
}

torch::Tensor SliceGrid::pixel_centres() const {
  const auto opt = torch::TensorOptions().dtype(torch::kFloat64);
  const torch::Tensor x = x0_m + (torch::arange(width, opt) + 0.5) * pixel_m;
  const torch::Tensor y = y1_m - (torch::arange(height, opt) + 0.5) * pixel_m;
  const torch::Tensor xx = x.view({1, width}).expand({height, width});
  const torch::Tensor yy = y.view({height, 1}).expand({height, width});
  return torch::stack({xx, yy, torch::full({height, width}, z_m, opt)}, 2)
      .reshape({-1, 3})
      .to(torch::kFloat32);
}

cv::Vec3b sdf_color(float sdf, double max_abs_m) {
  const float t = std::min(1.0f, std::abs(sdf) / static_cast<float>(max_abs_m));
  const cv::Vec3f& end = sdf >= 0 ? kPositive : kNegative;
  const cv::Vec3f c = cv::Vec3f(255.f, 255.f, 255.f) * (1.f - t) + end * t;
  return cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                   cv::saturate_cast<uchar>(c[2]));
}

cv::Mat colorize_sdf_slice(const torch::Tensor& sdf_in, const torch::Tensor& valid_in,
                           double max_abs_m) {
  check_tensor(sdf_in, "sdf", {-1, -1}, torch::kFloat32);
  if (!(max_abs_m > 0)) throw Error("SDF slice: max_abs_m must be positive");
  const int h = static_cast<int>(sdf_in.size(0)), w = static_cast<int>(sdf_in.size(1));
  const torch::Tensor sdf = sdf_in.contiguous();
  torch::Tensor ok = torch::isfinite(sdf);
  if (valid_in.defined()) {
    check_tensor(valid_in, "valid", {h, w}, torch::kBool);
    ok = ok & valid_in;
  }
  ok = ok.contiguous();
  const float* s = sdf.data_ptr<float>();
  const bool* v = ok.data_ptr<bool>();
  cv::Mat img(h, w, CV_8UC3);
  at::parallel_for(0, h, 16, [&](int64_t r0, int64_t r1) {
    for (int64_t r = r0; r < r1; ++r) {
      auto* row = img.ptr<cv::Vec3b>(static_cast<int>(r));
      for (int c = 0; c < w; ++c) {
        const int64_t i = r * w + c;
        row[c] = v[i] ? sdf_color(s[i], max_abs_m) : kUnobserved;
      }
    }
  });
  // Zero level set: of two valid neighbours with opposite signs, the one
  // closer to the surface turns black, giving a one-pixel line.
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const int64_t i = static_cast<int64_t>(r) * w + c;
      if (!v[i]) continue;
      for (const int64_t j : {c + 1 < w ? i + 1 : -1, r + 1 < h ? i + w : -1}) {
        if (j < 0 || !v[j] || (s[i] < 0) == (s[j] < 0)) continue;
        const int64_t k = std::abs(s[i]) <= std::abs(s[j]) ? i : j;
        img.at<cv::Vec3b>(static_cast<int>(k / w), static_cast<int>(k % w)) = kZeroLine;
      }
    }
  }
  return img;
}

cv::Mat render_sdf_slice(const PointFunction& sdf_fn, const Eigen::Vector3d& bounds_min,
                         const Eigen::Vector3d& bounds_max, double z_m, double pixel_size_m,
                         const PointFunction& valid_fn, double max_abs_m) {
  if (!sdf_fn) throw Error("SDF slice: no SDF function given");
  if (!(max_abs_m > 0)) throw Error("SDF slice: max_abs_m must be positive");
  const SliceGrid g = SliceGrid::make(bounds_min, bounds_max, z_m, pixel_size_m);
  torch::NoGradGuard no_grad;
  const torch::Tensor points = g.pixel_centres();
  const torch::Tensor sdf =
      eval_batched(sdf_fn, points, torch::kFloat32, "the SDF function").view({g.height, g.width});
  torch::Tensor valid;
  if (valid_fn) {
    valid = eval_batched(valid_fn, points, torch::kBool, "the validity function")
                .view({g.height, g.width});
  }
  const cv::Mat slice = colorize_sdf_slice(sdf, valid, max_abs_m);
  if (g.width < kLegendMinWidth) return slice;
  cv::Mat out(g.height + kLegendHeight, g.width, CV_8UC3, cv::Scalar(255, 255, 255));
  slice.copyTo(out(cv::Rect(0, 0, g.width, g.height)));
  draw_legend(out, g.height, max_abs_m, pixel_size_m);
  return out;
}

void write_sdf_slice_png(const std::string& path, const PointFunction& sdf_fn,
                         const Eigen::Vector3d& bounds_min, const Eigen::Vector3d& bounds_max,
                         double z_m, double pixel_size_m, const PointFunction& valid_fn,
                         double max_abs_m) {
  write_image(path, render_sdf_slice(sdf_fn, bounds_min, bounds_max, z_m, pixel_size_m, valid_fn,
                                     max_abs_m));
}

}  // namespace higs
