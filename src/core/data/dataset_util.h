// Parsing and validation shared by the dataset loaders: pose files, rigid
// transform checks, intrinsics files and frame file listings. Every error
// names the file and, where one applies, the frame index.
#pragma once
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/sensor/camera.h"

namespace higs {

// Largest |R^T R - I| entry and |det R - 1| accepted for a pose's rotation.
// Real trajectories store 6-9 significant digits, so 1e-3 accepts them while
// rejecting scaled or sheared matrices.
constexpr double kRigidTolerance = 1e-3;

// "frame 3 ('dir/pose/3.txt')" for error messages.
std::string frame_context(int64_t frame, const std::string& file);

// Checks that T is a finite rigid transform (orthonormal rotation with det +1
// within kRigidTolerance, last row 0 0 0 1) and returns it with the rotation
// projected onto SO(3) (nearest rotation by SVD), so that downstream SE(3)
// logarithms see an exact rotation. Throws naming the file and the frame.
Eigen::Matrix4d validated_pose(const Eigen::Matrix4d& T, const std::string& file, int64_t frame);

// Non-empty, non-comment ('#') lines of a text file split into numbers.
// `file` is named in errors (unreadable file, a token that is not a number).
std::vector<std::vector<double>> read_number_rows(const std::string& file);

// A file holding exactly 16 numbers (4x4 row-major, any line layout).
Eigen::Matrix4d read_matrix4_file(const std::string& file, int64_t frame);

// 12 or 16 numbers (3x4 or 4x4 row-major) -> 4x4.
Eigen::Matrix4d matrix_from_row(const std::vector<double>& row, const std::string& file,
                                int64_t line);

// K as 3x3 or 4x4 numbers (7-Scenes camera-intrinsics.txt, ScanNet
// intrinsic_depth.txt) with the image size given separately, read from
// `size_source` (named in the error when the principal point falls outside
// that size: a damaged first depth frame, not the intrinsics, is then to blame).
PinholeCamera read_intrinsics_txt(const std::string& file, int width, int height,
                                  const std::string& size_source = "");

// Intrinsics JSON: {"width","height","fx","fy","cx","cy"} at the top level, or
// the NICE-SLAM form {"camera": {"w","h","fx","fy","cx","cy","scale"}}.
// `depth_scale` (if given) receives "depth_scale"/"scale" when present.
PinholeCamera read_intrinsics_json(const std::string& file, double* depth_scale = nullptr);

// Writes {"width","height","fx","fy","cx","cy"} (+ "depth_scale" when > 0).
void write_intrinsics_json(const std::string& file, const PinholeCamera& cam,
                           double depth_scale = 0.0);

// Throws naming `what` when the camera has non-positive sizes or focal lengths.
void check_camera(const PinholeCamera& cam, const std::string& what);

// A file named by its frame number, e.g. "frame-000042.depth.png" -> 42.
struct IndexedFile {
  int64_t number = 0;
  std::string path;
};

// Files in `dir` named <prefix><digits><suffix>, sorted by the number.
std::vector<IndexedFile> list_indexed_files(const std::string& dir, const std::string& prefix,
                                            const std::string& suffix);

// Throws std::out_of_range-style higs::Error when i is outside [0, size).
void check_frame_index(int64_t i, int64_t size, const std::string& dataset);

// Throws "missing file" naming the frame when `file` does not exist.
void require_file(const std::string& file, int64_t frame);

}  // namespace higs
