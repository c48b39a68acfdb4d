#include "core/data/rgbd_files.h"

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/data/synth_folder.h"
#include "core/io/image_io.h"

#include <cstdio>
#include <filesystem>

namespace higs {

const RgbdFileEntry& RgbdFileDataset::entry(int64_t i) const {
  check_frame_index(i, size(), name_);
  return entries_[static_cast<size_t>(i)];
}

void RgbdFileDataset::finish_index(const std::string& root, bool has_poses) {
  if (entries_.empty()) throw Error(name_ + ": no frames found in '" + root + "'");
  check_camera(camera_, name_ + " '" + root + "'");
  has_poses_ = has_poses;
  const std::filesystem::path r(root);
  if (std::filesystem::is_directory(r / "instance") && std::filesystem::is_directory(r / "features")) {
    features_root_ = root;
  }
  gt_.T_world_sensor.clear();
  if (has_poses_) {
    gt_.T_world_sensor.reserve(entries_.size());
    for (const auto& e : entries_) gt_.T_world_sensor.push_back(e.T_world_cam);
  }
}

Frame RgbdFileDataset::frame(int64_t i) const {
  const RgbdFileEntry& e = entry(i);
  Frame f;
  f.index = i;
  f.timestamp_s = e.timestamp_s;
  f.sensor = SensorKind::kRgbd;
  f.T_world_sensor = e.T_world_cam;
  f.camera = camera_;
  f.source = e.depth_path;
  require_file(e.depth_path, i);
  try {
    f.depth = read_depth_png(e.depth_path, depth_scale_, depth_invalid_value_, camera_.width,
                             camera_.height);
    if (!e.rgb_path.empty()) {
      require_file(e.rgb_path, i);
      if (resize_rgb_to_depth_) {
        f.rgb = resize_rgb(read_rgb(e.rgb_path), camera_.width, camera_.height);
      } else {
        f.rgb = read_rgb(e.rgb_path, camera_.width, camera_.height);
      }
    }
    if (!features_root_.empty()) {
      char stem[16];
      std::snprintf(stem, sizeof(stem), "%06lld", static_cast<long long>(i));
      const std::filesystem::path r(features_root_);
      const std::string inst = (r / "instance" / (std::string(stem) + ".png")).string();
      const std::string feat = (r / "features" / (std::string(stem) + ".bin")).string();
      require_file(inst, i);
      require_file(feat, i);
      f.instance = read_instance_png(inst, kInstancePngOffset, camera_.width, camera_.height);
      f.instance_features = read_feature_table(feat);
      const int64_t hi = f.instance.numel() > 0 ? f.instance.max().item<int64_t>() : -1;
      if (hi >= f.instance_features.size(0)) {
        throw Error("'" + inst + "' names mask row " + std::to_string(hi) + " but '" + feat + "' has " +
                    std::to_string(f.instance_features.size(0)) + " rows");
      }
    }
  } catch (const Error& err) {
    throw Error(name_ + " frame " + std::to_string(i) + ": " + err.what());
  }
  return f;
}

}  // namespace higs
