#include "slam/baselines/tsdf_fusion.h"

#include "core/base/error.h"

#include <ATen/Parallel.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/geometry/eigen_bridge.h"
#include "core/mesh/marching_cubes.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace {

std::string frame_name(const Frame& f) {
  return "frame " + std::to_string(f.index) + (f.source.empty() ? "" : " ('" + f.source + "')");
}

// Depth with readings outside (min, max] set to 0 (invalid); checks the frame.
torch::Tensor usable_depth(const Frame& f, const TsdfFusionConfig& c) {
  if (!f.depth.defined()) throw Error("TSDF fusion: " + frame_name(f) + " has no depth image");
  if (f.depth.dim() != 2 || f.depth.size(0) != f.camera.height ||
      f.depth.size(1) != f.camera.width || f.depth.scalar_type() != torch::kFloat32) {
    throw Error("TSDF fusion: " + frame_name(f) + " depth is " + shape_string(f.depth) +
                ", expected float32 [" + std::to_string(f.camera.height) + "," +
                std::to_string(f.camera.width) + "]");
  }
  if (!is_rigid(f.T_world_sensor, 1e-4)) {
    throw Error("TSDF fusion: " + frame_name(f) + " pose is not a rigid transform");
  }
  const torch::Tensor d = f.depth.to(torch::kCPU);
  const torch::Tensor ok = (d > c.min_depth_m) & (d <= c.max_depth_m) & torch::isfinite(d);
  return torch::where(ok, d, torch::zeros_like(d)).contiguous();
}

// World points of the usable depth pixels: [N,3] float32.
torch::Tensor world_points(const Frame& f, const torch::Tensor& depth) {
  const torch::Tensor p = f.camera.unproject(depth);
  const Eigen::Matrix3d R = f.T_world_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = f.T_world_sensor.topRightCorner<3, 1>();
  return torch::matmul(p, to_tensor(R, torch::kFloat32).t()) +
         torch::tensor({t.x(), t.y(), t.z()}, torch::kFloat32).view({1, 3});
}

Eigen::Vector3d to_vec(const torch::Tensor& t3) {
  const torch::Tensor c = t3.to(torch::kFloat64).contiguous();
  const double* p = c.data_ptr<double>();
  return {p[0], p[1], p[2]};
}

}  // namespace

TsdfFusionConfig TsdfFusionConfig::from_json(const Json& j, const std::string& path) {
  TsdfFusionConfig c;
  ConfigReader r(j, path);
  r.get("voxel_size_m", c.voxel_size_m);
  r.get("truncation_voxels", c.truncation_voxels);
  r.get("margin_m", c.margin_m);
  r.get("min_depth_m", c.min_depth_m);
  r.get("max_depth_m", c.max_depth_m);
  r.get("max_weight", c.max_weight);
  r.get("max_voxels", c.max_voxels);
  r.finish();
  c.validate(path);
  return c;
}

Json TsdfFusionConfig::to_json() const {
  return Json{{"voxel_size_m", voxel_size_m}, {"truncation_voxels", truncation_voxels},
              {"margin_m", margin_m},         {"min_depth_m", min_depth_m},
              {"max_depth_m", max_depth_m},   {"max_weight", max_weight},
              {"max_voxels", max_voxels}};
}

void TsdfFusionConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(std::isfinite(voxel_size_m) && voxel_size_m > 0, p + "voxel_size_m",
                 "must be > 0", voxel_size_m);
  config_require(std::isfinite(truncation_voxels) && truncation_voxels >= 1,
                 p + "truncation_voxels", "must be >= 1", truncation_voxels);
  config_require(std::isfinite(margin_m) && margin_m >= 0, p + "margin_m", "must be >= 0", margin_m);
  config_require(std::isfinite(min_depth_m) && min_depth_m >= 0, p + "min_depth_m",
                 "must be >= 0", min_depth_m);
  config_require(max_depth_m > min_depth_m, p + "max_depth_m", "must be > min_depth_m",
                 max_depth_m);
  config_require(max_weight >= 0, p + "max_weight", "must be >= 0 (0 = no cap)", max_weight);
  config_require(max_voxels > 0, p + "max_voxels", "must be > 0", max_voxels);
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> observed_bounds(const std::vector<Frame>& frames,
                                                            const TsdfFusionConfig& config) {
  config.validate("tsdf");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Frame& f : frames) {
    const torch::Tensor p = world_points(f, usable_depth(f, config));
    if (p.size(0) == 0) continue;
    lo = lo.cwiseMin(to_vec(std::get<0>(p.min(0))));
    hi = hi.cwiseMax(to_vec(std::get<0>(p.max(0))));
  }
  if (!lo.allFinite()) throw Error("TSDF fusion: no frame has a valid depth reading");
  return {(lo.array() - config.margin_m).matrix(), (hi.array() + config.margin_m).matrix()};
}

TsdfVolume::TsdfVolume(const TsdfFusionConfig& config, const Eigen::Vector3d& bounds_min,
                       const Eigen::Vector3d& bounds_max)
    : config_(config), origin_(bounds_min) {
  config_.validate("tsdf");
  if (!bounds_min.allFinite() || !bounds_max.allFinite() ||
      !(bounds_max.array() > bounds_min.array()).all()) {
    throw Error("TSDF fusion: bounds must be finite with max > min");
  }
  int64_t total = 1;
  for (int a = 0; a < 3; ++a) {
    dims_[a] = static_cast<int64_t>(
                   std::ceil((bounds_max[a] - bounds_min[a]) / config_.voxel_size_m - 1e-9)) + 1;
    total *= dims_[a];
  }
  if (total > config_.max_voxels) {
    throw Error("TSDF fusion: " + std::to_string(dims_[0]) + " x " + std::to_string(dims_[1]) +
                " x " + std::to_string(dims_[2]) + " voxels exceed tsdf.max_voxels (" +
                std::to_string(config_.max_voxels) + ")");
  }
  const std::vector<int64_t> shape{dims_[0], dims_[1], dims_[2]};
  tsdf_ = torch::full(shape, static_cast<float>(config_.truncation_m()), torch::kFloat32);
  weight_ = torch::zeros(shape, torch::kFloat32);
}

void TsdfVolume::integrate(const Frame& frame) {
  const torch::Tensor depth = usable_depth(frame, config_);
  const torch::Tensor pts = world_points(frame, depth);
  ++frames_;
  if (pts.size(0) == 0) return;
  const double voxel = config_.voxel_size_m, trunc = config_.truncation_m();
  const Eigen::Matrix3d R = frame.T_world_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = frame.T_world_sensor.topRightCorner<3, 1>();

  // Voxels that can change: between the camera and the points, plus the band.
  const Eigen::Vector3d lo = (to_vec(std::get<0>(pts.min(0))).cwiseMin(t).array() - trunc).matrix();
  const Eigen::Vector3d hi = (to_vec(std::get<0>(pts.max(0))).cwiseMax(t).array() + trunc).matrix();
  int64_t first[3], last[3];
  for (int a = 0; a < 3; ++a) {
    first[a] = std::max<int64_t>(0, static_cast<int64_t>(std::floor((lo[a] - origin_[a]) / voxel)));
    last[a] = std::min<int64_t>(dims_[a] - 1,
                                static_cast<int64_t>(std::ceil((hi[a] - origin_[a]) / voxel)));
    if (first[a] > last[a]) return;
  }

  // Camera-frame position of lattice point (i,j,k) = c0 + i ax + j ay + k az.
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Vector3f c0 = (Rt * (origin_ - t)).cast<float>();
  const Eigen::Vector3f ax = (Rt.col(0) * voxel).cast<float>();
  const Eigen::Vector3f ay = (Rt.col(1) * voxel).cast<float>();
  const Eigen::Vector3f az = (Rt.col(2) * voxel).cast<float>();
  const PinholeCamera& cam = frame.camera;
  const float fx = cam.fx, fy = cam.fy, cx = cam.cx, cy = cam.cy;
  const int w = cam.width, h = cam.height;
  const float* d = depth.data_ptr<float>();
  float* tsdf = tsdf_.data_ptr<float>();
  float* weight = weight_.data_ptr<float>();
  const float truncf = static_cast<float>(trunc), cap = static_cast<float>(config_.max_weight);
  const int64_t ny = dims_[1], nz = dims_[2];

  at::parallel_for(first[0], last[0] + 1, 1, [&](int64_t i0, int64_t i1) {
    for (int64_t i = i0; i < i1; ++i) {
      for (int64_t j = first[1]; j <= last[1]; ++j) {
        const Eigen::Vector3f pij = c0 + static_cast<float>(i) * ax + static_cast<float>(j) * ay;
        const int64_t row = (i * ny + j) * nz;
        for (int64_t k = first[2]; k <= last[2]; ++k) {
          const Eigen::Vector3f p = pij + static_cast<float>(k) * az;
          if (!(p.z() > 1e-4f)) continue;
          const float xn = p.x() / p.z(), yn = p.y() / p.z();
          const int u = static_cast<int>(std::lround(fx * xn + cx));
          const int v = static_cast<int>(std::lround(fy * yn + cy));
          if (u < 0 || u >= w || v < 0 || v >= h) continue;
          const float dz = d[static_cast<int64_t>(v) * w + u];
          if (dz <= 0.f) continue;
          // Distance along the pixel's ray from the voxel to the measured surface.
          const float sdf = (dz - p.z()) * std::sqrt(1.f + xn * xn + yn * yn);
          if (sdf < -truncf) continue;
          const float value = std::min(sdf, truncf);
          const int64_t idx = row + k;
          const float w_old = weight[idx], w_new = w_old + 1.f;
          tsdf[idx] = (tsdf[idx] * w_old + value) / w_new;
          weight[idx] = cap > 0.f ? std::min(w_new, cap) : w_new;
        }
      }
    }
  });
}

TriangleMesh TsdfVolume::extract_mesh() const {
  return extract_mesh_from_volume(tsdf_, weight_ > 0, origin_, config_.voxel_size_m, 0.0, true);
}

int64_t TsdfVolume::memory_bytes() const {
  return static_cast<int64_t>(tsdf_.nbytes() + weight_.nbytes());
}

int64_t TsdfVolume::allocated_blocks(int64_t block) const {
  if (block < 1) throw Error("TsdfVolume::allocated_blocks: block must be >= 1, got " + std::to_string(block));
  torch::NoGradGuard no_grad;
  // A block-sparse TSDF allocates the blocks the truncation band passes
  // through; the free space in front of the band (here: voxels clamped to
  // +truncation) is not stored. Max over each block; ceil mode keeps the
  // partial blocks at the far faces.
  const torch::Tensor in_band = (weight_ > 0).logical_and(tsdf_.abs() < 0.999 * config_.truncation_m());
  const torch::Tensor w = in_band.to(torch::kFloat32).unsqueeze(0).unsqueeze(0);
  const torch::Tensor any = torch::max_pool3d(w, {block, block, block}, {block, block, block}, {0, 0, 0},
                                              {1, 1, 1}, /*ceil_mode=*/true);
  return (any > 0.5).sum().item<int64_t>();
}


TsdfVolume fuse_frames(const std::vector<Frame>& frames, const TsdfFusionConfig& config) {
  const auto [lo, hi] = observed_bounds(frames, config);
  TsdfVolume volume(config, lo, hi);
  for (const Frame& f : frames) volume.integrate(f);
  return volume;
}

}  // namespace higs
