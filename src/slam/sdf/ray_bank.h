// The valid depth rays of a set of posed frames, gathered once so that ray
// sampling for a whole batch of frames is a handful of tensor ops
// (sdf_sampling.h). RGB-D pixels become rays through the pixel with z = 1 in
// the camera frame and depth = z; LiDAR points become unit rays with
// depth = range. In both cases the measured point is depth * dir.
#pragma once
#include <torch/types.h>

#include <memory>
#include <vector>

#include "core/sensor/frame.h"

namespace higs {

// The most rays a frame can add: its pixels (RGB-D) or points (LiDAR).
int64_t frame_ray_capacity(const Frame& frame);

class RayBank {
 public:
  // Rays with depth outside (min_depth_m, max_depth_m] are dropped (0 marks
  // invalid depth); frames without any valid ray are kept with zero rays.
  RayBank(double min_depth_m, double max_depth_m)
      : min_depth_m_(min_depth_m), max_depth_m_(max_depth_m) {}

  // Appends one frame (RGB-D: depth [H,W] + camera; LiDAR: points [N,3] in
  // the sensor frame) with its pose T_world_sensor. Throws higs::Error naming
  // the frame when it carries no usable geometry.
  void add_frame(const Frame& frame);

  // Room for this many rays in all (frames x pixels for RGB-D) without the
  // storage moving; untouched room costs no memory. Optional: storage grows
  // by doubling otherwise.
  void reserve(int64_t rays);

  int64_t num_frames() const { return static_cast<int64_t>(count_.size()); }
  int64_t num_rays() const;
  // Frames with at least one valid ray (the ones worth sampling).
  torch::Tensor frames_with_rays() const;  // [K] int64

  // Concatenated storage (valid after the first add_frame).
  const torch::Tensor& dirs() const;            // [R,3] float32, sensor frame
  const torch::Tensor& depth() const;           // [R] float32
  const torch::Tensor& frame_offset() const;    // [F] int64, first ray of each frame
  const torch::Tensor& frame_count() const;     // [F] int64, rays of each frame
  const torch::Tensor& R_world_sensor() const;  // [F,3,3] float32
  const torch::Tensor& t_world_sensor() const;  // [F,3] float32

  // A uniform random subset (at most max_points, all when fewer) of the
  // measured points in the world frame, in bank order: [K,3] float32.
  // Seeded by `seed`, the same subset on every platform.
  torch::Tensor surface_points(int64_t max_points, uint64_t seed = 0) const;

  // The same rays under other poses (e.g. perturbed ones for training):
  // R [F,3,3], t [F,3] float32, one per frame. Ray tensors are shared.
  RayBank with_poses(const torch::Tensor& R_world_sensor, const torch::Tensor& t_world_sensor) const;

  double min_depth_m() const { return min_depth_m_; }
  double max_depth_m() const { return max_depth_m_; }

 private:
  void consolidate() const;  // the views of the stored rays, the pending poses concatenated
  void append_rays(const torch::Tensor& dirs, const torch::Tensor& depth);
  void grow_store(int64_t rows);
  int64_t capacity() const;

  double min_depth_m_, max_depth_m_;
  std::vector<int64_t> count_;
  // Rays are written once into storage with room to spare (a concatenation
  // of per-frame pieces touched twice the memory, and first touches of fresh
  // pages dominate at this size); rows [0, stored_) are in use. store_owner_
  // is shared by copies of the bank that see the same storage.
  torch::Tensor dir_store_, depth_store_;
  int64_t stored_ = 0;
  std::shared_ptr<int> store_owner_;
  // Poses wait here until a reader needs them concatenated.
  mutable std::vector<torch::Tensor> pending_R_, pending_t_;
  mutable torch::Tensor dirs_, depth_, offset_, count_t_, R_, t_;
  mutable bool consolidate_needed_ = false;
};

}  // namespace higs
