#include "core/data/kitti.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/io/ply_io.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> files_with_ext(const fs::path& dir, const std::string& ext) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ext) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// KITTI odometry calib.txt: the "Tr:" line holds T_cam0_velo (3x4).
Eigen::Matrix4d read_calib_tr(const std::string& file) {
  std::istringstream in(read_file(file));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key != "Tr:" && key != "Tr_velo_to_cam:") continue;
    std::vector<double> v;
    double x;
    while (ls >> x) v.push_back(x);
    if (v.size() != 12) {
      throw Error("kitti: '" + file + "' Tr has " + std::to_string(v.size()) +
                  " numbers, expected 12");
    }
    return validated_pose(matrix_from_row(v, file, 0), file, 0);
  }
  throw Error("kitti: '" + file + "' has no 'Tr:' line (T_cam0_velo)");
}

}  // namespace

torch::Tensor read_kitti_bin(const std::string& path) {
  if (!fs::exists(path)) throw Error("LiDAR scan '" + path + "' does not exist");
  const std::string bytes = read_file(path);
  if (bytes.size() % 16 != 0) {
    throw Error("LiDAR scan '" + path + "' has " + std::to_string(bytes.size()) +
                " bytes, not a multiple of 16 (float32 x,y,z,intensity per point)");
  }
  auto pts = torch::empty({static_cast<int64_t>(bytes.size() / 16), 4}, torch::kFloat32);
  std::memcpy(pts.data_ptr<float>(), bytes.data(), bytes.size());  // little-endian hosts
  return pts;
}

void write_kitti_bin(const std::string& path, const torch::Tensor& points) {
  TORCH_CHECK(points.dim() == 2 && (points.size(1) == 3 || points.size(1) == 4),
              "write_kitti_bin: points must be [N,3] or [N,4], got ", shape_string(points));
  check_tensor(points, "points", {-1, -1}, torch::kFloat32);
  auto p = points.cpu().contiguous();
  if (p.size(1) == 3) p = torch::cat({p, torch::zeros({p.size(0), 1}, p.options())}, 1);
  std::string bytes(static_cast<size_t>(p.numel()) * 4, '\0');
  std::memcpy(bytes.data(), p.data_ptr<float>(), bytes.size());
  write_file_atomic(path, bytes);
}

KittiLidarDataset::KittiLidarDataset(const std::string& path, KittiOptions options)
    : options_(std::move(options)) {
  const fs::path root(path);
  if (!fs::is_directory(root)) throw Error("kitti: folder '" + path + "' does not exist");
  for (const auto& dir : {root / "velodyne", root}) {
    for (const char* ext : {".bin", ".ply"}) {
      if (scans_.empty()) scans_ = files_with_ext(dir, ext);
    }
  }
  if (scans_.empty()) {
    throw Error("kitti: no .bin or .ply scans in '" + path + "' or its velodyne/ folder");
  }
  const int64_t n = size();

  std::string poses_file = options_.poses_file;
  const fs::path seq_poses =
      root.lexically_normal().parent_path().parent_path() / "poses" /
      (root.lexically_normal().filename().string() + ".txt");
  if (poses_file.empty() && fs::exists(root / "poses.txt")) poses_file = (root / "poses.txt").string();
  if (poses_file.empty() && fs::exists(seq_poses)) poses_file = seq_poses.string();
  const fs::path pair = root / "T_target_source.txt";

  if (!poses_file.empty()) {
    if (fs::exists(root / "calib.txt")) T_cam_velo_ = read_calib_tr((root / "calib.txt").string());
    const auto rows = read_number_rows(poses_file);
    if (static_cast<int64_t>(rows.size()) != n) {
      throw Error("kitti: '" + poses_file + "' has " + std::to_string(rows.size()) +
                  " poses for " + std::to_string(n) + " scans");
    }
    const Eigen::Matrix4d T_velo_cam = T_cam_velo_.inverse();
    for (int64_t i = 0; i < n; ++i) {
      const std::string where = poses_file + "' line '" + std::to_string(i + 1);
      const Eigen::Matrix4d T_world_cam =
          validated_pose(matrix_from_row(rows[static_cast<size_t>(i)], poses_file, i + 1),
                         where, i);
      poses_.push_back(T_velo_cam * T_world_cam * T_cam_velo_);
    }
    has_poses_ = true;
  } else if (fs::exists(pair)) {
    const Eigen::Matrix4d T_target_source = validated_pose(
        read_matrix4_file(pair.string(), 0), pair.string(), 0);
    for (const auto& s : scans_) {
      const std::string stem = fs::path(s).stem().string();
      if (stem != "source" && stem != "target") {
        throw Error("kitti: scan pair folder '" + path + "' holds '" + s +
                    "'; expected only source and target scans");
      }
      poses_.push_back(stem == "source" ? T_target_source : Eigen::Matrix4d::Identity());
    }
    has_poses_ = true;
  } else {
    poses_.assign(static_cast<size_t>(n), Eigen::Matrix4d::Identity());
  }

  if (fs::exists(root / "times.txt")) {
    for (const auto& r : read_number_rows((root / "times.txt").string())) {
      times_.push_back(r.empty() ? 0.0 : r[0]);
    }
    if (static_cast<int64_t>(times_.size()) != n) {
      throw Error("kitti: '" + (root / "times.txt").string() + "' has " +
                  std::to_string(times_.size()) + " times for " + std::to_string(n) + " scans");
    }
  } else {
    for (int64_t i = 0; i < n; ++i) times_.push_back(0.1 * static_cast<double>(i));
  }
  if (has_poses_) gt_.T_world_sensor = poses_;
}

const std::string& KittiLidarDataset::scan_path(int64_t i) const {
  check_frame_index(i, size(), name());
  return scans_[static_cast<size_t>(i)];
}

Frame KittiLidarDataset::frame(int64_t i) const {
  const std::string& file = scan_path(i);
  torch::Tensor xyz;
  try {
    if (fs::path(file).extension() == ".bin") {
      xyz = read_kitti_bin(file).slice(1, 0, 3);
    } else {
      xyz = read_ply(file).vertices;
    }
  } catch (const Error& e) {
    throw Error("kitti frame " + std::to_string(i) + ": " + e.what());
  }
  // Keep finite points within the range gate; a zero range is "no return".
  const auto range = xyz.norm(2, 1);
  auto keep = torch::isfinite(xyz).all(1) & (range > std::max(options_.min_range_m, 1e-9));
  if (options_.max_range_m > 0) keep &= range <= options_.max_range_m;
  Frame f;
  f.index = i;
  f.timestamp_s = times_[static_cast<size_t>(i)];
  f.sensor = SensorKind::kLidar;
  f.T_world_sensor = poses_[static_cast<size_t>(i)];
  f.points = xyz.index({keep}).contiguous();
  f.source = file;
  return f;
}

}  // namespace higs
