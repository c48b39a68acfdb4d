// Writing OpenCV images as files (the one image encoder: pictures such as SDF
// slices and mesh renders, and the dataset writer's depth / colour / instance
// PNGs), atomically, with errors that name the file.
#pragma once
#include <opencv2/core.hpp>

#include <string>

namespace higs {

// Any image OpenCV can encode (e.g. 16-bit PNG) -> file, the codec chosen by
// the extension, case-insensitive. Throws higs::Error.
void write_image_file(const std::string& path, const cv::Mat& image);

// Pictures. image: CV_8UC3 (BGR, OpenCV's order) or CV_8UC1 -> file; the format follows
// the extension (.png lossless, .jpg quality 95). Throws higs::Error.
void write_image(const std::string& path, const cv::Mat& image);

}  // namespace higs
