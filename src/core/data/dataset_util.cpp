#include "core/data/dataset_util.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/base/config.h"
#include "core/base/error.h"
#include "core/base/file_util.h"

namespace higs {
namespace fs = std::filesystem;

std::string frame_context(int64_t frame, const std::string& file) {
  return "frame " + std::to_string(frame) + " ('" + file + "')";
}

Eigen::Matrix4d validated_pose(const Eigen::Matrix4d& T, const std::string& file,
                               int64_t frame) {
  const std::string where = frame_context(frame, file);
  if (!T.allFinite()) throw Error("pose of " + where + " has NaN or infinite entries");
  const Eigen::RowVector4d last = T.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    std::ostringstream s;
    s << last;
    throw Error("pose of " + where + " is not rigid: last row is [" + s.str() +
                "], expected [0 0 0 1]");
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (ortho > kRigidTolerance || std::abs(det - 1.0) > kRigidTolerance) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "max |R^T R - I| = %.3g, det R = %.6g (tolerance %.0e)",
                  ortho, det, kRigidTolerance);
    throw Error("pose of " + where + " is not rigid: " + buf);
  }
  // Nearest rotation in the Frobenius norm: U V^T of the SVD (det is +1 here).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix4d out = T;
  out.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  return out;
}

std::vector<std::vector<double>> read_number_rows(const std::string& file) {
  if (!fs::exists(file)) throw Error("file '" + file + "' does not exist");
  std::istringstream in(read_file(file));
  std::vector<std::vector<double>> rows;
  std::string line;
  int64_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> row;
    std::istringstream ls(line);
    std::string tok;
    while (ls >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') {
        throw Error("'" + file + "' line " + std::to_string(line_no) + ": '" + tok +
                    "' is not a number");
      }
      row.push_back(v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

Eigen::Matrix4d read_matrix4_file(const std::string& file, int64_t frame) {
  if (!fs::exists(file)) throw Error("missing pose file for " + frame_context(frame, file));
  std::vector<double> v;
  for (const auto& r : read_number_rows(file)) v.insert(v.end(), r.begin(), r.end());
  if (v.size() != 16) {
    throw Error("pose file of " + frame_context(frame, file) + " has " +
                std::to_string(v.size()) + " numbers, expected 16 (4x4)");
  }
  Eigen::Matrix4d T;
  for (int k = 0; k < 16; ++k) T(k / 4, k % 4) = v[k];
  return T;
}

Eigen::Matrix4d matrix_from_row(const std::vector<double>& row, const std::string& file,
                                int64_t line) {
  if (row.size() != 12 && row.size() != 16) {
    throw Error("'" + file + "' line " + std::to_string(line) + ": " +
                std::to_string(row.size()) + " numbers, expected 12 (3x4) or 16 (4x4)");
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (size_t k = 0; k < row.size(); ++k) T(k / 4, k % 4) = row[k];
  return T;
}

void check_camera(const PinholeCamera& cam, const std::string& what) {
  if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0) ||
      !std::isfinite(cam.cx) || !std::isfinite(cam.cy)) {
    throw Error("invalid camera in " + what + ": " + std::to_string(cam.width) + "x" +
                std::to_string(cam.height) + " fx=" + std::to_string(cam.fx) +
                " fy=" + std::to_string(cam.fy) + " (sizes and focal lengths must be > 0)");
  }
}

PinholeCamera read_intrinsics_txt(const std::string& file, int width, int height, const std::string& size_source) {
  std::vector<double> v;
  for (const auto& r : read_number_rows(file)) v.insert(v.end(), r.begin(), r.end());
  if (v.size() != 9 && v.size() != 16) {
    throw Error("intrinsics file '" + file + "' has " + std::to_string(v.size()) +
                " numbers, expected a 3x3 or 4x4 matrix");
  }
  const int n = v.size() == 9 ? 3 : 4;
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = v[0];
  cam.cx = v[2];
  cam.fy = v[n + 1];
  cam.cy = v[n + 2];
  if (!size_source.empty() && !(cam.cx > 0 && cam.cx < width && cam.cy > 0 && cam.cy < height)) {
    throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " of '" + size_source +
                "' does not fit the intrinsics '" + file + "' (principal point " + std::to_string(cam.cx) + ", " +
                std::to_string(cam.cy) + "): is that depth image damaged?");
  }
  check_camera(cam, "'" + file + "'");
  return cam;
}

PinholeCamera read_intrinsics_json(const std::string& file, double* depth_scale) {
  const Json doc = load_json_file(file);
  const bool nested = doc.contains("camera");
  const Json& j = nested ? doc["camera"] : doc;
  auto number = [&](std::initializer_list<const char*> keys, bool required) -> double {
    for (const char* k : keys) {
      if (j.contains(k)) {
        if (!j[k].is_number()) throw Error("'" + file + "': key '" + k + "' is not a number");
        return j[k].get<double>();
      }
    }
    if (required) throw Error("'" + file + "': missing key '" + *keys.begin() + "'");
    return 0.0;
  };
  PinholeCamera cam;
  cam.width = static_cast<int>(number({"width", "w"}, true));
  cam.height = static_cast<int>(number({"height", "h"}, true));
  cam.fx = number({"fx"}, true);
  cam.fy = number({"fy"}, true);
  cam.cx = number({"cx"}, true);
  cam.cy = number({"cy"}, true);
  if (depth_scale) {
    const double s = number({"depth_scale", "scale"}, false);
    if (s > 0) *depth_scale = s;
  }
  check_camera(cam, "'" + file + "'");
  return cam;
}

void write_intrinsics_json(const std::string& file, const PinholeCamera& cam,
                           double depth_scale) {
  Json j = {{"width", cam.width}, {"height", cam.height}, {"fx", cam.fx},
            {"fy", cam.fy},       {"cx", cam.cx},         {"cy", cam.cy}};
  if (depth_scale > 0) j["depth_scale"] = depth_scale;
  write_file_atomic(file, j.dump(2) + "\n");
}

std::vector<IndexedFile> list_indexed_files(const std::string& dir, const std::string& prefix,
                                            const std::string& suffix) {
  std::vector<IndexedFile> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() + suffix.size()) continue;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (!std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
      continue;
    out.push_back({std::stoll(digits), e.path().string()});
  }
  std::sort(out.begin(), out.end(),
            [](const IndexedFile& a, const IndexedFile& b) { return a.number < b.number; });
  return out;
}

void check_frame_index(int64_t i, int64_t size, const std::string& dataset) {
  if (i < 0 || i >= size) {
    throw Error("frame index " + std::to_string(i) + " out of range for " + dataset + " (" +
                std::to_string(size) + " frames)");
  }
}

void require_file(const std::string& file, int64_t frame) {
  if (!fs::exists(file)) throw Error("missing file for " + frame_context(frame, file));
}

}  // namespace higs
