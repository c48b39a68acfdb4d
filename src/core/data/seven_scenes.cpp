#include "core/data/seven_scenes.h"

#include <algorithm>
#include <filesystem>

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/io/image_io.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

const char* kPrefix = "frame-";
const char* kDepthSuffix = ".depth.png";

bool has_frames(const std::string& dir) {
  return !list_indexed_files(dir, kPrefix, kDepthSuffix).empty();
}

// 7-Scenes nominal Kinect intrinsics (the dataset's documentation).
PinholeCamera default_camera() {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 585.0;
  c.cx = 320.0;
  c.cy = 240.0;
  return c;
}

}  // namespace

std::string SevenScenesDataset::find_sequence_dir(const std::string& path) {
  if (has_frames(path)) return path;
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(path, ec)) {
    if (e.is_directory() && has_frames(e.path().string())) found.push_back(e.path().string());
  }
  if (found.size() == 1) return found[0];
  if (found.empty()) return "";
  std::sort(found.begin(), found.end());
  std::string list;
  for (const auto& f : found) list += " '" + f + "'";
  throw Error("7scenes: '" + path + "' holds several sequences, name one:" + list);
}

SevenScenesDataset::SevenScenesDataset(const std::string& path, SevenScenesOptions options)
    : RgbdFileDataset("7scenes") {
  if (!fs::is_directory(path)) throw Error("7scenes: folder '" + path + "' does not exist");
  const std::string dir = find_sequence_dir(path);
  if (dir.empty()) {
    throw Error("7scenes: no frame-NNNNNN.depth.png files in '" + path + "' or its sub-folders");
  }
  depth_scale_ = options.depth_scale;
  depth_invalid_value_ = options.depth_invalid_value;
  const auto depth_files = list_indexed_files(dir, kPrefix, kDepthSuffix);

  // The intrinsics file carries no image size: take it from the first frame.
  const auto first = read_depth_png(depth_files.front().path, depth_scale_);
  const int w = static_cast<int>(first.size(1)), h = static_cast<int>(first.size(0));
  std::string k_file = options.intrinsics_file;
  if (k_file.empty()) {
    for (const auto& cand : {fs::path(dir) / "camera-intrinsics.txt",
                             fs::path(dir).parent_path() / "camera-intrinsics.txt"}) {
      if (fs::exists(cand)) {
        k_file = cand.string();
        break;
      }
    }
  }
  if (!k_file.empty()) {
    camera_ = read_intrinsics_txt(k_file, w, h, depth_files.front().path);
  } else {
    camera_ = default_camera();
    if (camera_.width != w || camera_.height != h) {
      throw Error("7scenes: depth '" + depth_files.front().path + "' is " + std::to_string(w) +
                  "x" + std::to_string(h) +
                  " but no camera-intrinsics.txt was found and the default camera is 640x480");
    }
  }

  for (const auto& d : depth_files) {
    const int64_t i = static_cast<int64_t>(entries_.size());
    const std::string stem = d.path.substr(0, d.path.size() - std::string(kDepthSuffix).size());
    RgbdFileEntry e;
    e.depth_path = d.path;
    for (const char* ext : {".color.png", ".color.jpg"}) {
      if (fs::exists(stem + ext)) {
        e.rgb_path = stem + ext;
        break;
      }
    }
    const std::string pose_file = stem + ".pose.txt";
    e.T_world_cam = validated_pose(read_matrix4_file(pose_file, i), pose_file, i);
    e.timestamp_s = static_cast<double>(d.number) / 30.0;
    entries_.push_back(std::move(e));
  }
  finish_index(dir, true);
}

}  // namespace higs
