// ScanNet scenes as written by ScanNet's SensReader export.
//
//   color/N.jpg                     colour (1296x968), resized to the depth size
//   depth/N.png                     16-bit, millimetres, 0 = invalid (640x480)
//   pose/N.txt                      4x4 row-major camera-to-world
//   intrinsic/intrinsic_depth.txt   4x4 (or 3x3) K of the depth camera
// N = 0,1,2,... without zero padding (sorted numerically; gaps allowed).
// The image size comes from the first depth image; every frame must match.
// ScanNet marks lost tracking with "-inf" poses: by default such a frame is
// an error naming it; skip_invalid_poses drops those frames from the index.
// Timestamps are N / 30.
#pragma once
#include "core/data/rgbd_files.h"

namespace higs {

struct ScanNetOptions {
  double depth_scale = 1000.0;
  bool skip_invalid_poses = false;
};

class ScanNetDataset : public RgbdFileDataset {
 public:
  explicit ScanNetDataset(const std::string& path, ScanNetOptions options = {});
  int64_t skipped_frames() const { return skipped_; }

 private:
  int64_t skipped_ = 0;
};

}  // namespace higs
