// The submap local SLAM is building (Sec. 3.4.1 of the paper): a dense
// hierarchical grid anchored at its first keyframe (T_world_submap),
// the keyframes it was mapped from, their observed-space marks and the Adam
// state of its features. The grid grows (grid_growth.h) whenever a keyframe
// sees beyond it, up to max_extent_m per axis; a keyframe that would need
// more is refused, and the caller starts a new submap with it.
//
// Mapping (per keyframe): poses fixed, the features are optimised for
// `iterations` Adam steps on the SDF cost (slam/sdf/sdf_loss.h) of rays from
// a window of keyframes: the latest one plus window - 1 drawn at random from
// the submap's earlier keyframes ("the latest frame and randomly sampled
// historical frames", Sec. 4.1). The encoders stay off (incremental
// setting). With joint_window the window's pose corrections eps are
// optimised together with the features (Eq. local_slam as written, plus the
// trust region); the submap's first keyframe never moves, since it fixes the
// submap's frame.
#pragma once
#include <torch/types.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/base/config.h"
#include "core/grid/hierarchical_grid.h"
#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_map_io.h"
#include "slam/mapping/grid_builder.h"
#include "slam/sdf/observed_grid.h"
#include "slam/sdf/ray_bank.h"
#include "slam/sdf/sdf_loss.h"
#include "slam/sdf/sdf_sampling.h"
#include "slam/tracking/frame_tracker.h"
#include "slam/tracking/trust_region.h"

namespace torch::optim {
class Adam;
}

namespace higs {

struct KeyframeMappingConfig {
  int iterations = 10;             // Adam steps per keyframe
  int bootstrap_iterations = 60;   // for the first keyframe of a submap
  int window = 10;                 // keyframes per step: the latest + window - 1 from history
  double learning_rate = 0.01;     // features (the batch mapper's step, LocalMappingConfig)
  SdfSamplingConfig sampling = default_sampling();
  SdfLossConfig loss;
  bool joint_window = false;       // also optimise the window's pose corrections
  double pose_learning_rate = 5e-4;
  TrustRegionConfig trust_region;

  static SdfSamplingConfig default_sampling();  // 100 rays per keyframe and step
  static KeyframeMappingConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct SubmapConfig {
  // Where a submap's frame sits, given its first keyframe's pose T:
  //   "position": at T's position with the world's axes (the default);
  //   "pose":     at T itself (the paper's wording).
  // A dense grid is a box along its frame's axes; a camera's axes are
  // tilted against the walls, so the box around the same room grows. On
  // synth:1 (40 frames, 5 submaps) "pose" gave 30.6 MB of features, the
  // world's axes keep each box tight around what the submap saw. Alignment
  // corrects T_world_submap either way.
  std::string anchor = "position";
  int keyframes_per_submap = 10;  // a new submap after this many keyframes
  double max_extent_m = 10.0;     // a submap's box never grows beyond this per axis
  GridBuilderConfig grid;         // levels and margin around the observed points
  GridInitConfig init;
  double observed_voxel_m = 0.0;  // 0 = the finest level's voxel
  int64_t bounds_points = 4000;   // surface points per keyframe used for the box

  static SubmapConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class ActiveSubmap {
 public:
  // Starts a submap at `first`'s pose T_world_sensor (anchored as
  // submap.anchor says) and adds `first` as its first keyframe (not yet mapped).
  ActiveSubmap(const Frame& first, const Eigen::Matrix4d& T_world_sensor, SdfDecoder decoder,
               const SubmapConfig& submap, const KeyframeMappingConfig& mapping, uint64_t seed);
  ~ActiveSubmap();
  ActiveSubmap(const ActiveSubmap&) = delete;
  ActiveSubmap& operator=(const ActiveSubmap&) = delete;

  // Adds a keyframe at its pose, growing the grid to cover what it sees.
  // Returns false, changing nothing, when the submap already holds
  // keyframes_per_submap keyframes or its box would exceed max_extent_m.
  bool add_keyframe(const Frame& frame, const Eigen::Matrix4d& T_world_sensor);
  // Mapping iterations on the window of the latest keyframe (see above).
  // Returns the mean cost of the steps.
  double map(int iterations);

  // Tracks a frame against this submap's field with the features frozen,
  // on the samples that fall into observed cells at the guess T_hat (all of
  // them when fewer than a tenth or 64 do).
  TrackingResult track(const FrameSamples& samples, const Eigen::Matrix4d& T_hat,
                       const TrackingConfig& config);

  int num_keyframes() const { return int(keyframe_frames_.size()); }
  const std::vector<int64_t>& keyframe_frames() const { return keyframe_frames_; }
  // Keyframe poses in the world (joint_window mapping corrects them).
  std::vector<Eigen::Matrix4d> keyframe_poses() const;
  const Eigen::Matrix4d& T_world_submap() const { return T_world_submap_; }
  const GridSpec& spec() const { return grid_->spec(); }
  int growths() const { return growths_; }

  // The submap as a map part: its field (grid + decoder + pose) and observed grid.
  SdfSubmap finish() const;

 private:
  bool covers_or_grows(const torch::Tensor& points_submap);
  void rebuild_optimizer();
  torch::Tensor keyframe_to_submap() const;  // [K,4,4] float64

  SubmapConfig c_;
  KeyframeMappingConfig mc_;
  SdfDecoder decoder_;
  Eigen::Matrix4d T_world_submap_;
  HierarchicalGrid grid_{nullptr};
  std::unique_ptr<ObservedGridBuilder> observed_;
  std::unique_ptr<torch::optim::Adam> opt_;
  RayBank rays_;  // keyframe rays in their own sensor frames (identity poses)
  std::vector<Eigen::Matrix4d> T_submap_keyframe_;
  std::vector<int64_t> keyframe_frames_;
  at::Generator gen_;
  int growths_ = 0;
};

}  // namespace higs
