// Local SLAM in one streaming pass (Sec. 3.4.1 of the paper): every frame is
// tracked against the active submap (frame_tracker.h) from the odometry
// guess T_hat = T_{k-1} * motion (odometry_source.h); every keyframe is
// added to the active submap and mapped (active_submap.h). A new submap
// starts, anchored at the keyframe's pose, when the active one holds
// keyframes_per_submap keyframes or would grow beyond its maximum extent;
// closed submaps keep their features. The first frame starts the first
// submap and bootstraps it with mapping.bootstrap_iterations steps.
//
// Keyframes: every keyframe_every frames, or earlier once the pose has moved
// keyframe_translation_m or keyframe_rotation_deg from the last keyframe.
// With track_frames = false the odometry poses are kept as they are and only
// mapped ("odometry + mapping").
#pragma once
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "core/base/config.h"
#include "core/sensor/frame.h"
#include "models/decoders/sdf_decoder.h"
#include "models/fields/sdf_map_io.h"
#include "slam/submaps/active_submap.h"
#include "slam/tracking/frame_tracker.h"
#include "slam/tracking/odometry_source.h"

namespace higs {

struct LocalSlamConfig {
  bool track_frames = true;
  int keyframe_every = 10;               // the paper's Table 3 stride
  double keyframe_translation_m = 0.4;  // 0 = off
  double keyframe_rotation_deg = 15.0;  // 0 = off
  uint64_t seed = 0;
  TrackingConfig tracking;
  KeyframeMappingConfig mapping;
  SubmapConfig submaps;
  OdometrySourceConfig odometry;

  // The keys above, read from / written into the owner's object (the
  // `slam` config section holds them beside its own keys).
  void read(ConfigReader& r);
  void write(Json& j) const;
  static LocalSlamConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

struct SlamFrameRecord {
  int64_t index = 0;  // dataset frame index
  double timestamp_s = 0;
  Eigen::Matrix4d T_world_sensor = Eigen::Matrix4d::Identity();  // the estimate
  Eigen::Matrix4d T_world_odometry = Eigen::Matrix4d::Identity();  // odometry alone
  int submap = 0;
  bool keyframe = false;
  int tracking_iterations = 0;
  bool tracking_converged = false;
};

struct SlamTimings {
  double odometry_s = 0, tracking_s = 0, mapping_s = 0, submaps_s = 0;
  int64_t frames = 0, keyframes = 0, tracked_frames = 0;
  double processing_s() const { return odometry_s + tracking_s + mapping_s + submaps_s; }
  Json to_json() const;
};

class LocalSlam {
 public:
  LocalSlam(SdfDecoder decoder, const LocalSlamConfig& config, std::unique_ptr<OdometrySource> odometry);
  ~LocalSlam();

  // Processes the next frame (in order); returns its record.
  const SlamFrameRecord& process(const Frame& frame);

  // Closes the active submap and returns every submap as one map. The
  // keyframe records carry the final (joint_window-corrected) poses.
  SdfMap finish();

  const std::vector<SlamFrameRecord>& frames() const { return frames_; }
  const SlamTimings& timings() const { return timings_; }
  int active_submap() const { return int(closed_.size()); }

 private:
  bool is_keyframe(const Frame& frame, const Eigen::Matrix4d& T) const;
  void start_submap(const Frame& frame, const Eigen::Matrix4d& T);
  void close_submap();

  LocalSlamConfig c_;
  SdfDecoder decoder_;
  std::unique_ptr<OdometrySource> odometry_;
  std::unique_ptr<ActiveSubmap> active_;
  std::vector<SdfSubmap> closed_;
  std::vector<SlamFrameRecord> frames_;
  std::vector<size_t> record_of_frame_;  // dataset frame index -> frames_ row (keyframes only)
  SlamTimings timings_;
  Eigen::Matrix4d last_keyframe_pose_ = Eigen::Matrix4d::Identity();
  int64_t frames_since_keyframe_ = 0;
};

}  // namespace higs
