#include "core/viz/dataset_preview.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "core/base/error.h"
#include "core/io/image_io.h"
#include "core/base/tensor_check.h"

namespace higs {

torch::Tensor colorize_depth(const torch::Tensor& depth, double min_m, double max_m) {
  check_tensor(depth, "depth", {-1, -1}, torch::kFloat32);
  const auto d = depth.cpu().contiguous();
  const auto valid = d > 0;
  if (max_m <= 0) {
    const auto v = d.index({valid});
    max_m = v.numel() > 0 ? v.quantile(0.99).item<double>() : 1.0;
  }
  const double span = std::max(max_m - min_m, 1e-6);
  auto u8 = ((d - min_m) / span).clamp(0.0, 1.0).mul(255.0).to(torch::kUInt8).contiguous();
  cv::Mat gray(static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), CV_8UC1, u8.data_ptr());
  cv::Mat bgr, rgb;
  cv::applyColorMap(gray, bgr, cv::COLORMAP_TURBO);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  auto out = torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8).clone();
  out.index_put_({~valid}, 0);
  return out;
}

torch::Tensor colorize_instance(const torch::Tensor& instance) {
  check_tensor(instance, "instance", {-1, -1}, torch::kInt32);
  const auto ids = instance.cpu().to(torch::kInt64);
  // Integer hash (Knuth multiplicative) spreads neighbouring ids over hues.
  const auto h = torch::remainder((ids + 17) * static_cast<int64_t>(2654435761), static_cast<int64_t>(16777216));
  auto rgb = torch::stack({torch::div(h, 65536, "floor"),
                           torch::remainder(torch::div(h, 256, "floor"), 256),
                           torch::remainder(h, 256)},
                          2);
  rgb = (rgb / 2 + 96).to(torch::kUInt8);  // mid-bright colours
  rgb.index_put_({ids == -1}, 0);
  return rgb;
}

torch::Tensor preview_strip(const std::vector<Frame>& frames) {
  if (frames.empty()) throw Error("preview: no frames");
  const int64_t h = frames[0].depth.size(0), w = frames[0].depth.size(1);
  std::vector<torch::Tensor> columns;
  for (const Frame& f : frames) {
    if (!f.depth.defined() || f.depth.size(0) != h || f.depth.size(1) != w) {
      throw Error("preview: frame " + std::to_string(f.index) + " has no depth of the first frame's size");
    }
    const auto grey = torch::full({h, w, 3}, 128, torch::kUInt8);
    columns.push_back(torch::cat({colorize_depth(f.depth),
                                  f.rgb.defined() ? f.rgb.cpu() : grey,
                                  f.instance.defined() ? colorize_instance(f.instance) : grey},
                                 0));
  }
  return torch::cat(columns, 1).contiguous();
}

void write_preview_png(const Dataset& ds, const std::string& path, int count) {
  const int64_t n = ds.size();
  if (n <= 0) throw Error("preview: dataset '" + ds.name() + "' has no frames");
  count = static_cast<int>(std::min<int64_t>(std::max(count, 1), n));
  std::vector<Frame> frames;
  for (int k = 0; k < count; ++k) {
    const int64_t i = count == 1 ? 0 : (k * (n - 1)) / (count - 1);
    frames.push_back(ds.frame(i));
  }
  write_rgb(path, preview_strip(frames));
}

}  // namespace higs
