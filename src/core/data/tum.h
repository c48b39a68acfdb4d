// TUM RGB-D benchmark sequences.
//
//   rgb.txt, depth.txt     "timestamp path" per line ('#' comments), paths
//                          relative to the sequence folder
//   groundtruth.txt        "timestamp tx ty tz qx qy qz qw" camera-to-world
//                          (optional: without it poses are identity and the
//                          dataset has no ground truth)
//   depth PNGs             16-bit, depth_m = value / 5000, 0 = invalid
// Frames follow depth.txt: each depth image is paired with the nearest colour
// image within max_dt_s (else the frame has no colour) and with the pose
// interpolated (linear + slerp) between the two ground-truth samples that
// bracket it, when both lie within max_pose_gap_s; depth frames without a
// pose are dropped (as TUM's associate.py does).
// Intrinsics: options.intrinsics_file, else intrinsics.json in the folder,
// else the published ROS-default calibration of freiburg1/2/3 by folder name,
// else freiburg1 (640x480).
#pragma once
#include "core/data/rgbd_files.h"

namespace higs {

struct TumOptions {
  double depth_scale = 5000.0;
  double max_dt_s = 0.02;        // colour <-> depth association
  double max_pose_gap_s = 0.1;   // ground-truth samples around a depth frame
  std::string intrinsics_file;   // JSON, see read_intrinsics_json
};

class TumDataset : public RgbdFileDataset {
 public:
  explicit TumDataset(const std::string& path, TumOptions options = {});
  // freiburg 1/2/3 calibration chosen from the folder name (default fr1).
  static PinholeCamera default_camera(const std::string& path);
  int64_t dropped_frames() const { return dropped_; }

 private:
  int64_t dropped_ = 0;
};

}  // namespace higs
