// Classical TSDF fusion, the volumetric baseline of the mapping benchmark:
// posed depth frames are fused into a dense voxel lattice of truncated
// signed distances with per-voxel weights (Curless & Levoy, "A Volumetric
// Method for Building Complex Models from Range Images", SIGGRAPH 1996), using
// the projective distance of KinectFusion (Newcombe et al., ISMAR 2011,
// Sec. 3.3): each voxel centre is projected into the frame, the measured
// depth at that pixel gives the distance along the ray, values beyond the
// truncation band in front are clamped, voxels more than the band behind the
// surface are left alone, and the running weighted average is kept. The
// mesh is the zero level set through marching cubes over observed voxels.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <array>
#include <utility>
#include <vector>

#include "core/base/config.h"
#include "core/sensor/frame.h"
#include "core/mesh/mesh.h"

namespace higs {

struct TsdfFusionConfig {
  double voxel_size_m = 0.02;
  double truncation_voxels = 4.0;  // band half-width in voxels (3-5 is usual)
  double margin_m = 0.1;           // added around the observed points' bounds
  double min_depth_m = 0.0;        // depths outside (min, max] are ignored
  double max_depth_m = 10.0;
  double max_weight = 0.0;         // cap of the per-voxel weight, 0 = none
  int64_t max_voxels = int64_t{1} << 28;  // refuse larger lattices (memory guard)

  static TsdfFusionConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
  double truncation_m() const { return truncation_voxels * voxel_size_m; }
};

// Axis-aligned bounds (world) of the back-projected depth of `frames`,
// enlarged by margin_m. Throws when no frame has a valid depth pixel.
std::pair<Eigen::Vector3d, Eigen::Vector3d> observed_bounds(const std::vector<Frame>& frames,
                                                            const TsdfFusionConfig& config);

class TsdfVolume {
 public:
  // Lattice point (i,j,k) sits at bounds_min + (i,j,k) * voxel_size_m with
  // ceil(extent / voxel) + 1 points per axis (the marching-cubes convention).
  TsdfVolume(const TsdfFusionConfig& config, const Eigen::Vector3d& bounds_min,
             const Eigen::Vector3d& bounds_max);

  // frame: depth [H,W] float32 metres (0 = invalid), camera, T_world_sensor
  // (camera points into the world). Only voxels inside the box spanned by
  // the camera centre and the frame's points (plus the band) are visited.
  void integrate(const Frame& frame);

  // Zero level set of the fused field over voxels with weight > 0:
  // vertices [V,3] float32 world, faces oriented towards free space.
  TriangleMesh extract_mesh() const;

  // Bytes of the dense tsdf and weight arrays as allocated here (the whole
  // box; no TSDF user stores a room this way, so reports use the next one).
  int64_t memory_bytes() const;

  // What a block-sparse TSDF (voxblox, Open3D's VoxelBlockGrid) stores of the
  // same field: the `block`^3-voxel blocks (aligned to the lattice origin)
  // that hold a fused voxel inside the truncation band (free space in front
  // of the band is not stored). Bytes = blocks x block^3 x 8 (tsdf and weight
  // float32); the block index itself is not counted.
  int64_t allocated_blocks(int64_t block = 8) const;
  int64_t block_sparse_memory_bytes(int64_t block = 8) const {
    return block_sparse_bytes(allocated_blocks(block), block);
  }
  // Bytes of `blocks` blocks of block^3 voxels (tsdf + weight float32).
  static int64_t block_sparse_bytes(int64_t blocks, int64_t block = 8) {
    return blocks * block * block * block * int64_t(2 * sizeof(float));
  }

  const torch::Tensor& tsdf() const { return tsdf_; }      // [nx,ny,nz] float32, metres
  const torch::Tensor& weight() const { return weight_; }  // [nx,ny,nz] float32
  const Eigen::Vector3d& origin() const { return origin_; }
  const std::array<int64_t, 3>& dims() const { return dims_; }
  int64_t frames_integrated() const { return frames_; }
  const TsdfFusionConfig& config() const { return config_; }

 private:
  TsdfFusionConfig config_;
  Eigen::Vector3d origin_;
  std::array<int64_t, 3> dims_{};
  torch::Tensor tsdf_;
  torch::Tensor weight_;
  int64_t frames_ = 0;
};

// Bounds from the frames (observed_bounds), then every frame integrated.
TsdfVolume fuse_frames(const std::vector<Frame>& frames, const TsdfFusionConfig& config);

}  // namespace higs
