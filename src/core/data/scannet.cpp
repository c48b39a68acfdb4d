#include "core/data/scannet.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/io/image_io.h"

namespace higs {
namespace fs = std::filesystem;

ScanNetDataset::ScanNetDataset(const std::string& path, ScanNetOptions options)
    : RgbdFileDataset("scannet") {
  const fs::path root(path);
  for (const char* sub : {"depth", "pose", "intrinsic"}) {
    if (!fs::is_directory(root / sub)) {
      throw Error("scannet: '" + path + "' has no " + sub +
                  "/ folder (expected color/ depth/ pose/ intrinsic/)");
    }
  }
  depth_scale_ = options.depth_scale;
  resize_rgb_to_depth_ = true;
  const auto depth_files = list_indexed_files((root / "depth").string(), "", ".png");
  if (depth_files.empty()) throw Error("scannet: no depth/N.png files in '" + path + "'");

  const auto first = read_depth_png(depth_files.front().path, depth_scale_);
  std::string k_file = (root / "intrinsic" / "intrinsic_depth.txt").string();
  if (!fs::exists(k_file)) throw Error("scannet: missing intrinsics file '" + k_file + "'");
  camera_ = read_intrinsics_txt(k_file, static_cast<int>(first.size(1)), static_cast<int>(first.size(0)),
                                depth_files.front().path);

  for (const auto& d : depth_files) {
    const int64_t i = static_cast<int64_t>(entries_.size());
    const std::string n = std::to_string(d.number);
    const std::string pose_file = (root / "pose" / (n + ".txt")).string();
    const Eigen::Matrix4d T = read_matrix4_file(pose_file, i);
    if (!T.allFinite() && options.skip_invalid_poses) {
      ++skipped_;
      continue;
    }
    RgbdFileEntry e;
    e.depth_path = d.path;
    const fs::path rgb = root / "color" / (n + ".jpg");
    if (fs::exists(rgb)) e.rgb_path = rgb.string();
    try {
      e.T_world_cam = validated_pose(T, pose_file, i);
    } catch (const Error& err) {
      throw Error(std::string("scannet: ") + err.what() +
                  (T.allFinite() ? "" : " (set skip_invalid_poses to drop such frames)"));
    }
    e.timestamp_s = static_cast<double>(d.number) / 30.0;
    entries_.push_back(std::move(e));
  }
  if (skipped_ > 0) {
    spdlog::warn("scannet: skipped {} frames with invalid (-inf/NaN) poses in '{}'", skipped_,
                 path);
  }
  finish_index(path, true);
}

}  // namespace higs
