// Replica sequences in the NICE-SLAM layout.
//
//   <scene>/results/frameNNNNNN.jpg   colour (1200x680 in NICE-SLAM's render)
//   <scene>/results/depthNNNNNN.png   16-bit, depth_m = value / 6553.5
//   <scene>/traj.txt                  line N = frame N: 16 numbers, 4x4 row-major
//                                     camera-to-world (OpenCV camera axes)
//   cam_params.json                   {"camera": {"w","h","fx","fy","cx","cy","scale"}}
//                                     in <scene> or its parent (NICE-SLAM puts it
//                                     beside the scene folders)
//   <scene>_mesh.ply or <scene>.ply   optional ground-truth mesh, in <scene>
//                                     or its parent (the benchmark's GT)
// `path` may be the scene folder or its parent when that holds exactly one
// scene. Frames are the depth images present (traj.txt may list more poses);
// timestamps are the frame number / 30.
#pragma once
#include "core/data/rgbd_files.h"

namespace higs {

struct ReplicaOptions {
  double depth_scale = 0.0;   // 0 = cam_params.json "scale", else 6553.5
  std::string cam_params_file;  // "" = search <scene> and its parent
  std::string mesh_file;        // "" = search <scene> and its parent; "none" = no GT mesh
};

class ReplicaDataset : public RgbdFileDataset {
 public:
  explicit ReplicaDataset(const std::string& path, ReplicaOptions options = {});
  // The scene folder (holding results/ and traj.txt) under `path`, "" if none.
  static std::string find_scene_dir(const std::string& path);
};

}  // namespace higs
