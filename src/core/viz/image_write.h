// Writing OpenCV images (the pictures HIGS produces: SDF slices, mesh
// renders) as files, atomically, with errors that name the file.
#pragma once
#include <opencv2/core.hpp>

#include <string>

namespace higs {

// image: CV_8UC3 (BGR, OpenCV's order) or CV_8UC1 -> file; the format follows
// the extension (.png lossless, .jpg quality 95). Throws higs::Error.
void write_image(const std::string& path, const cv::Mat& image);

}  // namespace higs
