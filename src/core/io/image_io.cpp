#include "core/io/image_io.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <vector>

#include "core/base/error.h"
#include "core/io/image_write.h"
#include "core/base/file_util.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

std::string depth_name(int cv_depth) {
  switch (cv_depth) {
    case CV_8U: return "8-bit";
    case CV_16U: return "16-bit";
    case CV_16S: return "16-bit signed";
    case CV_32F: return "32-bit float";
    default: return "type " + std::to_string(cv_depth);
  }
}

// Decodes any image as stored (bit depth and channels untouched).
cv::Mat load_unchanged(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error("image file '" + path + "' does not exist");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error("cannot decode image '" + path + "': " + e.what());
  }
  if (m.empty()) throw Error("cannot decode image '" + path + "' (corrupt or unknown format)");
  return m;
}

void check_size(const cv::Mat& m, const std::string& path, int w, int h) {
  if ((w > 0 && m.cols != w) || (h > 0 && m.rows != h)) {
    throw Error("image '" + path + "' is " + std::to_string(m.cols) + "x" +
                std::to_string(m.rows) + ", expected " + std::to_string(w) + "x" +
                std::to_string(h) + " (camera intrinsics)");
  }
}

void check_single_channel(const cv::Mat& m, const std::string& path, const char* what) {
  if (m.channels() != 1) {
    throw Error(std::string(what) + " image '" + path + "' has " +
                std::to_string(m.channels()) + " channels, expected 1");
  }
}

// A contiguous CPU tensor's memory viewed as a cv::Mat (no copy).
cv::Mat as_mat(const torch::Tensor& t, int type) {
  return cv::Mat(static_cast<int>(t.size(0)), static_cast<int>(t.size(1)), type, t.data_ptr());
}

}  // namespace

torch::Tensor read_depth_png(const std::string& path, double scale, int invalid_value,
                             int expect_width, int expect_height) {
  if (!(scale > 0)) throw Error("depth scale must be positive for '" + path + "'");
  cv::Mat m = load_unchanged(path);
  check_single_channel(m, path, "depth");
  if (m.depth() != CV_16U) {
    throw Error("depth image '" + path + "' is " + depth_name(m.depth()) +
                ", expected a 16-bit PNG");
  }
  check_size(m, path, expect_width, expect_height);
  auto depth = torch::empty({m.rows, m.cols}, torch::kFloat32);
  float* out = depth.data_ptr<float>();
  const float inv_scale = static_cast<float>(1.0 / scale);
  for (int v = 0; v < m.rows; ++v) {
    const uint16_t* row = m.ptr<uint16_t>(v);
    float* o = out + static_cast<int64_t>(v) * m.cols;
    for (int u = 0; u < m.cols; ++u) {
      const int raw = row[u];
      o[u] = (raw == invalid_value) ? 0.f : static_cast<float>(raw) * inv_scale;
    }
  }
  return depth;
}

void write_depth_png(const std::string& path, const torch::Tensor& depth, double scale) {
  check_tensor(depth, "depth", {-1, -1}, torch::kFloat32);
  if (!(scale > 0)) throw Error("depth scale must be positive for '" + path + "'");
  auto d = depth.cpu().contiguous();
  cv::Mat m(static_cast<int>(d.size(0)), static_cast<int>(d.size(1)), CV_16UC1);
  const float* in = d.data_ptr<float>();
  for (int v = 0; v < m.rows; ++v) {
    uint16_t* row = m.ptr<uint16_t>(v);
    const float* src = in + static_cast<int64_t>(v) * m.cols;
    for (int u = 0; u < m.cols; ++u) {
      const double q = std::isfinite(src[u]) && src[u] > 0 ? std::round(src[u] * scale) : 0.0;
      row[u] = (q > 0 && q <= 65535.0) ? static_cast<uint16_t>(q) : 0;
    }
  }
  write_image_file(path, m);
}

torch::Tensor read_rgb(const std::string& path, int expect_width, int expect_height) {
  cv::Mat m = load_unchanged(path);
  if (m.depth() != CV_8U) {
    throw Error("colour image '" + path + "' is " + depth_name(m.depth()) +
                ", expected 8 bits per channel");
  }
  check_size(m, path, expect_width, expect_height);
  cv::Mat rgb;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB); break;
    default:
      throw Error("colour image '" + path + "' has " + std::to_string(m.channels()) +
                  " channels, expected 1, 3 or 4");
  }
  auto out = torch::empty({rgb.rows, rgb.cols, 3}, torch::kUInt8);
  cv::Mat dst = as_mat(out, CV_8UC3);
  rgb.copyTo(dst);
  return out;
}

void write_rgb(const std::string& path, const torch::Tensor& rgb) {
  check_tensor(rgb, "rgb", {-1, -1, 3}, torch::kUInt8);
  auto t = rgb.cpu().contiguous();
  cv::Mat bgr;
  cv::cvtColor(as_mat(t, CV_8UC3), bgr, cv::COLOR_RGB2BGR);
  write_image_file(path, bgr);
}

torch::Tensor read_instance_png(const std::string& path, int offset, int expect_width,
                                int expect_height) {
  cv::Mat m = load_unchanged(path);
  check_single_channel(m, path, "instance");
  if (m.depth() != CV_16U && m.depth() != CV_8U) {
    throw Error("instance image '" + path + "' is " + depth_name(m.depth()) +
                ", expected a 16-bit or 8-bit PNG");
  }
  check_size(m, path, expect_width, expect_height);
  cv::Mat ids;
  m.convertTo(ids, CV_32S, 1.0, -static_cast<double>(offset));
  auto out = torch::empty({ids.rows, ids.cols}, torch::kInt32);
  cv::Mat dst = as_mat(out, CV_32SC1);
  ids.copyTo(dst);
  return out;
}

void write_instance_png(const std::string& path, const torch::Tensor& instance, int offset) {
  check_tensor(instance, "instance", {-1, -1}, torch::kInt32);
  auto t = instance.cpu().contiguous();
  if (t.numel() > 0) {
    const int lo = t.min().item<int>(), hi = t.max().item<int>();
    if (lo + offset < 0 || hi + offset > 65535) {
      throw Error("instance ids [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "] do not fit a 16-bit PNG with offset " + std::to_string(offset) +
                  " ('" + path + "')");
    }
  }
  cv::Mat m;
  as_mat(t, CV_32SC1).convertTo(m, CV_16U, 1.0, static_cast<double>(offset));
  write_image_file(path, m);
}

torch::Tensor resize_rgb(const torch::Tensor& rgb, int width, int height) {
  check_tensor(rgb, "rgb", {-1, -1, 3}, torch::kUInt8);
  TORCH_CHECK(width > 0 && height > 0, "resize_rgb: size must be positive");
  auto t = rgb.cpu().contiguous();
  if (t.size(0) == height && t.size(1) == width) return t;
  const bool shrink = width < t.size(1) && height < t.size(0);
  auto out = torch::empty({height, width, 3}, torch::kUInt8);
  cv::Mat dst = as_mat(out, CV_8UC3);
  cv::resize(as_mat(t, CV_8UC3), dst, cv::Size(width, height), 0, 0,
             shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

}  // namespace higs
