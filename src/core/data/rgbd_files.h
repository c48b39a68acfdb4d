// Shared base of the RGB-D loaders that read one depth PNG (+ optional colour
// image) per frame: the constructor of each format builds the frame index
// (file names, validated poses, timestamps); frame(i) decodes the images
// lazily, so a long sequence never sits in memory.
//
// External vision-language features (every RGB-D format): when the dataset
// root holds the folders instance/ and features/, frame i (in the loader's
// frame order, after any stride) also reads instance/NNNNNN.png (16-bit,
// value = mask row + 16, 15 = no mask) and features/NNNNNN.bin (the
// HIGSFEAT table of synth_folder.h, one row per mask), NNNNNN = i with six
// digits: the way users bring their own SAM masks + CLIP features.
#pragma once
#include <string>
#include <vector>

#include "core/data/dataset.h"

namespace higs {

struct RgbdFileEntry {
  std::string depth_path;
  std::string rgb_path;  // "" = no colour for this frame
  Eigen::Matrix4d T_world_cam = Eigen::Matrix4d::Identity();  // validated rigid
  double timestamp_s = 0.0;
};

class RgbdFileDataset : public Dataset {
 public:
  std::string name() const override { return name_; }
  int64_t size() const override { return static_cast<int64_t>(entries_.size()); }
  SensorKind sensor() const override { return SensorKind::kRgbd; }
  // depth [H,W] float32 m (camera size), rgb [H,W,3] uint8 when the format has colour.
  Frame frame(int64_t i) const override;
  const GroundTruth* ground_truth() const override { return has_poses_ ? &gt_ : nullptr; }

  const PinholeCamera& camera() const { return camera_; }
  double depth_scale() const { return depth_scale_; }
  const RgbdFileEntry& entry(int64_t i) const;

 protected:
  explicit RgbdFileDataset(std::string name) : name_(std::move(name)) {}
  // Call at the end of a subclass constructor: checks the index is non-empty
  // and the camera valid, and fills the ground-truth poses.
  void finish_index(const std::string& root, bool has_poses);

  std::string name_;
  PinholeCamera camera_;
  double depth_scale_ = 1000.0;
  int depth_invalid_value_ = -1;  // stored value meaning "no depth" besides 0
  bool resize_rgb_to_depth_ = false;  // ScanNet: colour is larger than depth
  std::vector<RgbdFileEntry> entries_;
  GroundTruth gt_;
  bool has_poses_ = false;
  std::string features_root_;  // "" = no external features
};

}  // namespace higs
