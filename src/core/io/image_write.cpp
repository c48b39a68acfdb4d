#include "core/io/image_write.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <vector>

#include "core/base/error.h"
#include "core/base/file_util.h"

namespace higs {

void write_image_file(const std::string& path, const cv::Mat& image) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext.empty()) throw Error("image file '" + path + "' has no extension (.png, .jpg)");
  std::vector<int> params;
  if (ext == ".jpg" || ext == ".jpeg") params = {cv::IMWRITE_JPEG_QUALITY, 95};
  if (ext == ".png") params = {cv::IMWRITE_PNG_COMPRESSION, 3};
  std::vector<uchar> buf;
  try {
    if (!cv::imencode(ext, image, buf, params)) throw Error("cannot encode image '" + path + "'");
  } catch (const cv::Exception& e) {
    throw Error("cannot encode image '" + path + "': " + e.what());
  }
  write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

void write_image(const std::string& path, const cv::Mat& image) {
  if (image.empty()) throw Error("cannot write an empty image to '" + path + "'");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1) {
    throw Error("image for '" + path + "' must be 8-bit with 1 or 3 channels");
  }
  write_image_file(path, image);
}

}  // namespace higs
