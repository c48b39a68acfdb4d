// 7-Scenes / 3DMatch / SUN3D RGB-D sequences.
//
// Layout (one sequence folder):
//   frame-NNNNNN.depth.png   16-bit, millimetres; 0 and 65535 = invalid
//   frame-NNNNNN.color.png | .color.jpg   8-bit colour (optional)
//   frame-NNNNNN.pose.txt    4x4 row-major camera-to-world (T_world_cam)
//   camera-intrinsics.txt    3x3 K, in the sequence folder or its parent;
//                            absent -> 7-Scenes nominal 585/585/320/240
// The image size comes from the first depth image; every frame must match.
// Given a scene folder (e.g. "redkitchen/" with seq-01/, or "data/"), the
// single sub-folder holding frames is used; several -> an error listing them.
// Frame numbers may have gaps; timestamps are number / 30 (Kinect rate).
#pragma once
#include "core/data/rgbd_files.h"

namespace higs {

struct SevenScenesOptions {
  double depth_scale = 1000.0;
  int depth_invalid_value = 65535;
  std::string intrinsics_file;  // "" = camera-intrinsics.txt beside the frames or default
};

class SevenScenesDataset : public RgbdFileDataset {
 public:
  explicit SevenScenesDataset(const std::string& path, SevenScenesOptions options = {});
  // The folder holding frame-*.depth.png under `path` ("" when none).
  static std::string find_sequence_dir(const std::string& path);
};

}  // namespace higs
