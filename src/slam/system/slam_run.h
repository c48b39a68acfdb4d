// One local SLAM run from a dataset to outputs (`higs_infer slam`, the SLAM
// benchmark) and one localisation run against a saved map (`higs_infer
// localize`). Both stream the dataset's frames in order, time every phase
// and evaluate what the dataset lets them: ATE / RPE against its poses
// (core/geometry/trajectory_metrics.h, SE(3)-aligned ATE as evo's default),
// and for SLAM the fused mesh against the ground-truth mesh (same region
// rule as `map`: gt within metrics.region_radius_m of the keyframes' depth
// points, placed with the reference poses when there are any).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/data/dataset.h"
#include "core/geometry/trajectory.h"
#include "core/geometry/trajectory_metrics.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_metrics.h"
#include "models/fields/sdf_map_io.h"
#include "slam/alignment/submap_alignment.h"
#include "slam/system/local_slam.h"

namespace higs {

// JSON: the LocalSlamConfig keys and the keys below in one object.
struct SlamRunConfig {
  LocalSlamConfig slam;
  double mesh_voxel_m = 0.02;
  int64_t max_frames = 0;    // 0 = every frame
  int64_t frame_stride = 1;  // use every n-th frame
  int64_t eval_observed_points = 300000;
  MeshMetricsConfig metrics;
  RpeConfig rpe;  // default: consecutive frames

  static SlamRunConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct SlamRunResult {
  SdfMap map;
  TriangleMesh mesh;
  Trajectory estimate, odometry;  // one pose per processed frame
  Trajectory reference;           // the dataset's poses of those frames (empty without)
  std::vector<SlamFrameRecord> frames;
  std::optional<SubmapAlignmentResult> alignment;  // when run_slam aligned the submaps
  // {"frames", "keyframes", "submaps", "odometry", "tracking", "timings_s"
  //  {load, odometry, tracking, mapping, submaps, meshing, evaluation},
  //  "fps", "tracking_ms_per_frame", "mapping_ms_per_keyframe",
  //  "real_time_factor", "map_bytes", and with reference poses "ate"/"rpe" of
  //  the estimate and "odometry_ate"/"odometry_rpe"; with a GT mesh the
  //  mesh metrics as `map` writes them}
  Json metrics;
};

// odometry: a make_odometry_source name. Throws higs::Error (one line) for
// an odometry the dataset cannot serve or frames without depth. With
// `align`, the submaps are aligned at the end (Algorithm 2) before meshing
// and evaluation, and every frame moves with the submap it was tracked in
// (T' = T'_submap T_submap^-1 T).
SlamRunResult run_slam(const Dataset& dataset, SdfDecoder decoder, const SlamRunConfig& config,
                       const std::string& odometry, const SubmapAlignmentConfig* align = nullptr);

struct LocalizeConfig {
  TrackingConfig tracking;
  // The first frame starts from a guess that may be far off (the initial
  // pose); it gets a longer, wider search: this many iterations at a
  // constant-then-decaying step relocalise_learning_rate, trust region
  // radius relocalise_radius_m.
  int relocalise_iterations = 300;
  double relocalise_learning_rate = 2e-3;
  double relocalise_radius_m = 0.3;
  OdometrySourceConfig odometry;
  int64_t max_frames = 0;
  int64_t frame_stride = 1;
  uint64_t seed = 0;
  RpeConfig rpe;

  static LocalizeConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct LocalizeResult {
  Trajectory estimate, reference;
  Json metrics;  // {"frames", "fps", "tracking_ms_per_frame", "timings_s", "ate", "rpe", ...}
};

// Tracks every frame against `map`'s fused field with frozen features (no
// mapping), from initial_pose (default: the dataset's pose of the first
// frame) and the odometry's motion guesses. Throws higs::Error for a
// non-rigid or non-finite initial pose.
LocalizeResult run_localization(const Dataset& dataset, const SdfMap& map, const LocalizeConfig& config,
                                const std::string& odometry,
                                const std::optional<Eigen::Matrix4d>& initial_pose);

// {"ate": AteResult (se3), "rpe": RpeResult} of an estimate against a reference.
Json trajectory_accuracy(const Trajectory& reference, const Trajectory& estimate, const RpeConfig& rpe);

}  // namespace higs
