// Small dataset folders in each documented layout, written by the tests
// themselves (no TUM/ScanNet/KITTI sample can be shipped), plus checks shared
// by the loader tests.
#pragma once
#include <gtest/gtest.h>
#include <torch/types.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "core/sensor/camera.h"
#include "core/data/dataset.h"
#include "core/base/error.h"
#include "core/io/image_io.h"

namespace higs::test {

// Expects `fn` to throw higs::Error whose message contains every `parts` entry.
inline void expect_error(const std::function<void()>& fn, const std::vector<std::string>& parts) {
  try {
    fn();
  } catch (const higs::Error& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "message: " << msg << "\nlacks: " << p;
    return;
  }
  ADD_FAILURE() << "expected a higs::Error";
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

inline std::string matrix_text(const Eigen::Matrix4d& T, int rows = 4, bool one_line = false) {
  std::string s;
  char buf[64];
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof(buf), "%.12f", T(r, c));
      s += buf;
      s += (c == 3 && !one_line) ? "\n" : " ";
    }
  }
  if (one_line) s.back() = '\n';
  return s;
}

// A smooth, deterministic pose for frame i (small rotation and translation).
inline Eigen::Matrix4d fixture_pose(int i) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0.1 * i, -0.02 * i, 0.5 + 0.03 * i);
  return T;
}

// Depth [H,W] float32 with values in [0.5, 4.5] m and a few zeros (seeded).
inline torch::Tensor fixture_depth(int w, int h, int seed) {
  auto g = at::detail::createCPUGenerator(1000 + seed);
  auto d = torch::rand({h, w}, g, torch::kFloat32) * 4.0 + 0.5;
  d.index_put_({torch::rand({h, w}, g, torch::kFloat32) < 0.1}, 0.0f);
  return d;
}

inline torch::Tensor fixture_rgb(int w, int h, int seed) {
  auto g = at::detail::createCPUGenerator(2000 + seed);
  return torch::randint(0, 256, {h, w, 3}, g, torch::kUInt8);
}

inline PinholeCamera fixture_camera(int w, int h) {
  PinholeCamera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 0.8 * w;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

// Largest absolute difference between two 4x4 matrices.
inline double pose_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// Depth quantised the way a PNG with `scale` stores it (reference for reads).
inline torch::Tensor quantised(const torch::Tensor& depth, double scale) {
  return torch::round(depth * scale) / scale;
}

// Fraction of a's valid pixels (every `step`-th) that land inside b's image
// with b's depth within tol_m of the predicted depth: a check that depth
// scale, intrinsics and camera-to-world poses are mutually consistent.
inline double reprojection_agreement(const Frame& a, const Frame& b, double tol_m, int step = 4) {
  const auto da = a.depth.accessor<float, 2>();
  const auto db = b.depth.accessor<float, 2>();
  const Eigen::Matrix4d T_b_a = b.T_world_sensor.inverse() * a.T_world_sensor;
  int64_t total = 0, good = 0;
  for (int v = 0; v < a.camera.height; v += step) {
    for (int u = 0; u < a.camera.width; u += step) {
      const float z = da[v][u];
      if (z <= 0) continue;
      const Eigen::Vector4d p((u - a.camera.cx) / a.camera.fx * z, (v - a.camera.cy) / a.camera.fy * z, z, 1);
      const Eigen::Vector4d q = T_b_a * p;
      if (q.z() <= 0.1) continue;
      const int ub = static_cast<int>(std::lround(b.camera.fx * q.x() / q.z() + b.camera.cx));
      const int vb = static_cast<int>(std::lround(b.camera.fy * q.y() / q.z() + b.camera.cy));
      if (ub < 0 || vb < 0 || ub >= b.camera.width || vb >= b.camera.height) continue;
      if (db[vb][ub] <= 0) continue;
      ++total;
      if (std::abs(db[vb][ub] - q.z()) < tol_m) ++good;
    }
  }
  return total == 0 ? 0.0 : static_cast<double>(good) / static_cast<double>(total);
}

}  // namespace higs::test
