// Pose trajectories and their common file formats.
//   TUM:   "timestamp tx ty tz qx qy qz qw" per line, '#' comments
//          (vision.in.tum.de/data/datasets/rgbd-dataset/file_formats).
//   KITTI: 12 numbers per line, the row-major 3x4 [R|t] of T_world_cam; the
//          timestamps come from a separate times file (or are frame indices).
//   EuRoC: ground-truth state CSV "timestamp_ns, px, py, pz, qw, qx, qy, qz, ..."
//          with a '#' header line.
// Quaternions are Hamilton; on read, a norm more than 1e-2 from 1 is an error,
// the rest is normalised. Errors name the file and line. These are the only
// readers and writers of these formats (the dataset loaders use them).
#pragma once
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace higs {

struct Trajectory {
  std::vector<double> timestamps_s;
  std::vector<Eigen::Matrix4d> T_world_sensor;

  size_t size() const { return T_world_sensor.size(); }
  bool empty() const { return T_world_sensor.empty(); }
  // Trajectory with only the poses at `indices`, in that order.
  Trajectory subset(const std::vector<size_t>& indices) const;
};

// Throws higs::Error naming the file (and line) when unreadable or malformed.
Trajectory read_tum_trajectory(const std::string& path);
// Writes atomically; 9 decimals for timestamps and translations.
void write_tum_trajectory(const std::string& path, const Trajectory& trajectory);
// `times_path` empty: timestamps are the frame indices 0, 1, 2, ...
Trajectory read_kitti_trajectory(const std::string& path, const std::string& times_path = "");
// Writes the 12 numbers per pose atomically (timestamps are not written).
void write_kitti_trajectory(const std::string& path, const Trajectory& trajectory);
Trajectory read_euroc_groundtruth(const std::string& path);

// Matches stamps of `a` and `b` as TUM's associate.py does: all pairs with
// |a_i - (b_j + offset_s)| < max_diff_s, taken greedily by increasing
// difference, each stamp used at most once. Returns (i, j) sorted by i.
std::vector<std::pair<size_t, size_t>> associate_timestamps(const std::vector<double>& a,
                                                            const std::vector<double>& b,
                                                            double max_diff_s,
                                                            double offset_s = 0.0);

// Associates two trajectories and keeps only the matched poses, in the same
// order in both (so pose k of the first pairs with pose k of the second).
std::pair<Trajectory, Trajectory> associate(const Trajectory& ref, const Trajectory& est,
                                            double max_diff_s = 0.01, double offset_s = 0.0);

}  // namespace higs
