// KITTI-style LiDAR sequences -> Frames with `points` [N,3] (sensor kLidar).
//
// Scans (first layout found wins):
//   velodyne/NNNNNN.bin | NNNNNN.bin   float32 little-endian x,y,z,intensity per point
//   velodyne/*.ply | *.ply             PLY vertices x,y,z (other properties ignored)
// sorted by file name. Poses (optional):
//   poses.txt in the folder, or ../../poses/<folder name>.txt (KITTI odometry
//   tree dataset/sequences/00 + dataset/poses/00.txt): one line per scan, 12
//   numbers = 3x4 row-major T_world_cam0 (or 16 = 4x4).
//   calib.txt "Tr: <12 numbers>" = T_cam0_velo (absent -> identity). The LiDAR
//   pose is T_world_velo = Tr^-1 * T_world_cam0 * Tr, i.e. the world frame is
//   the LiDAR frame of scan 0 (z up), the convention LiDAR odometry uses.
// Scan pair (small_gicp layout): source.ply + target.ply + T_target_source.txt
//   (4x4, p_target = T * p_source): world = target frame, so scan "source"
//   gets T_target_source and "target" the identity.
// Without poses: identity poses and no ground truth. times.txt (one time per
// line) gives timestamps, else scan index * 0.1 s (10 Hz).
// Non-finite points and points closer than min_range_m (and exact zeros, the
// "no return" of many drivers) are dropped.
#pragma once
#include <string>
#include <vector>

#include "core/data/dataset.h"

namespace higs {

struct KittiOptions {
  double min_range_m = 0.0;
  double max_range_m = 0.0;  // 0 = no limit
  std::string poses_file;    // "" = search as documented
};

class KittiLidarDataset : public Dataset {
 public:
  explicit KittiLidarDataset(const std::string& path, KittiOptions options = {});
  std::string name() const override { return "kitti"; }
  int64_t size() const override { return static_cast<int64_t>(scans_.size()); }
  SensorKind sensor() const override { return SensorKind::kLidar; }
  // points [N,3] float32 in the LiDAR frame; T_world_sensor = T_world_velo.
  Frame frame(int64_t i) const override;
  const GroundTruth* ground_truth() const override { return has_poses_ ? &gt_ : nullptr; }

  const Eigen::Matrix4d& T_cam_velo() const { return T_cam_velo_; }
  const std::string& scan_path(int64_t i) const;

 private:
  KittiOptions options_;
  std::vector<std::string> scans_;
  std::vector<Eigen::Matrix4d> poses_;
  std::vector<double> times_;
  Eigen::Matrix4d T_cam_velo_ = Eigen::Matrix4d::Identity();
  GroundTruth gt_;
  bool has_poses_ = false;
};

// Reads a KITTI .bin scan -> [N,4] float32 (x,y,z,intensity); throws naming
// the file when its size is not a multiple of 16 bytes.
torch::Tensor read_kitti_bin(const std::string& path);

// points: [N,3] or [N,4] float32 -> .bin with 4 floats per point (intensity 0
// when absent). Written atomically.
void write_kitti_bin(const std::string& path, const torch::Tensor& points);

}  // namespace higs
