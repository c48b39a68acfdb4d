#include "slam/system/local_slam.h"

#include <cmath>
#include <map>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/geometry/eigen_bridge.h"
#include "core/geometry/trajectory_metrics.h"

namespace higs {

void LocalSlamConfig::read(ConfigReader& r) {
  r.get("track_frames", track_frames);
  r.get("keyframe_every", keyframe_every);
  r.get("keyframe_translation_m", keyframe_translation_m);
  r.get("keyframe_rotation_deg", keyframe_rotation_deg);
  r.get("seed", seed);
  r.section("tracking", tracking);
  r.section("mapping", mapping);
  r.section("submaps", submaps);
  r.section("odometry", odometry);
}

void LocalSlamConfig::write(Json& j) const {
  j["track_frames"] = track_frames;
  j["keyframe_every"] = keyframe_every;
  j["keyframe_translation_m"] = keyframe_translation_m;
  j["keyframe_rotation_deg"] = keyframe_rotation_deg;
  j["seed"] = seed;
  j["tracking"] = tracking.to_json();
  j["mapping"] = mapping.to_json();
  j["submaps"] = submaps.to_json();
  j["odometry"] = odometry.to_json();
}

LocalSlamConfig LocalSlamConfig::from_json(const Json& j, const std::string& path) {
  LocalSlamConfig c;
  ConfigReader r(j, path);
  c.read(r);
  r.finish();
  c.validate(path);
  return c;
}

Json LocalSlamConfig::to_json() const {
  Json j = Json::object();
  write(j);
  return j;
}

void LocalSlamConfig::validate(const std::string& path) const {
  config_require(keyframe_every >= 1, config_key_path(path, "keyframe_every"), "must be >= 1", keyframe_every);
  config_require(std::isfinite(keyframe_translation_m) && keyframe_translation_m >= 0,
                 config_key_path(path, "keyframe_translation_m"), "must be >= 0 (0 = off)", keyframe_translation_m);
  config_require(std::isfinite(keyframe_rotation_deg) && keyframe_rotation_deg >= 0,
                 config_key_path(path, "keyframe_rotation_deg"), "must be >= 0 (0 = off)", keyframe_rotation_deg);
  tracking.validate(config_key_path(path, "tracking"));
  mapping.validate(config_key_path(path, "mapping"));
  submaps.validate(config_key_path(path, "submaps"));
  odometry.validate(config_key_path(path, "odometry"));
}

Json SlamTimings::to_json() const {
  return {{"odometry_s", odometry_s},         {"tracking_s", tracking_s}, {"mapping_s", mapping_s},
          {"submaps_s", submaps_s},           {"processing_s", processing_s()},
          {"frames", frames},                 {"keyframes", keyframes},   {"tracked_frames", tracked_frames}};
}

LocalSlam::LocalSlam(SdfDecoder decoder, const LocalSlamConfig& c, std::unique_ptr<OdometrySource> odometry)
    : c_(c), decoder_(std::move(decoder)), odometry_(std::move(odometry)) {
  c_.validate("slam");
  if (!odometry_) throw Error("LocalSlam: no odometry source");
}

LocalSlam::~LocalSlam() = default;

bool LocalSlam::is_keyframe(const Frame&, const Eigen::Matrix4d& T) const {
  if (frames_since_keyframe_ >= c_.keyframe_every) return true;
  const Eigen::Matrix4d d = last_keyframe_pose_.inverse() * T;
  if (c_.keyframe_translation_m > 0 && d.topRightCorner<3, 1>().norm() >= c_.keyframe_translation_m) return true;
  if (c_.keyframe_rotation_deg > 0 &&
      rotation_angle_deg(d.topLeftCorner<3, 3>()) >= c_.keyframe_rotation_deg) {
    return true;
  }
  return false;
}

void LocalSlam::start_submap(const Frame& frame, const Eigen::Matrix4d& T) {
  const uint64_t seed = c_.seed * 1000003ULL + uint64_t(closed_.size()) * 7919ULL + 17ULL;
  active_ = std::make_unique<ActiveSubmap>(frame, T, decoder_, c_.submaps, c_.mapping, seed);
}

void LocalSlam::close_submap() {
  if (!active_) return;
  // Keyframe poses as mapping left them (joint_window corrects them).
  const auto poses = active_->keyframe_poses();
  const auto& kf = active_->keyframe_frames();
  for (size_t k = 0; k < kf.size(); ++k) {
    if (kf[k] >= 0 && size_t(kf[k]) < record_of_frame_.size() && record_of_frame_[size_t(kf[k])] != size_t(-1)) {
      frames_[record_of_frame_[size_t(kf[k])]].T_world_sensor = poses[k];
    }
  }
  closed_.push_back(active_->finish());
  active_.reset();
}

const SlamFrameRecord& LocalSlam::process(const Frame& f) {
  SlamFrameRecord rec;
  rec.index = f.index;
  rec.timestamp_s = f.timestamp_s;
  auto t0 = Clock::now();
  const Eigen::Matrix4d motion = odometry_->motion(f, f.index);
  timings_.odometry_s += seconds_since(t0);
  const bool first = frames_.empty();
  if (first) {
    rec.T_world_odometry = odometry_->start_pose(f);
    if (!is_rigid(rec.T_world_odometry, 1e-4)) {
      throw Error("slam: the start pose of frame " + std::to_string(f.index) + " is not a finite rigid transform");
    }
    rec.T_world_sensor = rec.T_world_odometry;
  } else {
    rec.T_world_odometry = frames_.back().T_world_odometry * motion;
    const Eigen::Matrix4d T_hat = frames_.back().T_world_sensor * motion;
    rec.T_world_sensor = T_hat;
    if (c_.track_frames) {
      t0 = Clock::now();
      const FrameSamples s = sample_frame(f, c_.tracking.sampling, c_.seed * 7919ULL + uint64_t(f.index));
      const TrackingResult r = active_->track(s, T_hat, c_.tracking);
      rec.T_world_sensor = r.T_world_sensor;
      rec.tracking_iterations = r.iterations;
      rec.tracking_converged = r.converged;
      timings_.tracking_s += seconds_since(t0);
      ++timings_.tracked_frames;
    }
  }
  odometry_->observe_estimate(rec.T_world_sensor);

  ++frames_since_keyframe_;
  if (first || is_keyframe(f, rec.T_world_sensor)) {
    rec.keyframe = true;
    frames_since_keyframe_ = 0;
    last_keyframe_pose_ = rec.T_world_sensor;
    ++timings_.keyframes;
    int iterations = c_.mapping.iterations;
    t0 = Clock::now();
    if (first || !active_->add_keyframe(f, rec.T_world_sensor)) {
      close_submap();
      start_submap(f, rec.T_world_sensor);
      iterations = c_.mapping.bootstrap_iterations;
    }
    timings_.submaps_s += seconds_since(t0);
    t0 = Clock::now();
    active_->map(iterations);
    timings_.mapping_s += seconds_since(t0);
  }
  rec.submap = active_submap();
  if (rec.keyframe) {
    if (f.index >= int64_t(record_of_frame_.size())) record_of_frame_.resize(size_t(f.index) + 1, size_t(-1));
    record_of_frame_[size_t(f.index)] = frames_.size();
  }
  frames_.push_back(rec);
  ++timings_.frames;
  return frames_.back();
}

SdfMap LocalSlam::finish() {
  close_submap();
  SdfMap map;
  map.submaps = closed_;
  return map;
}

}  // namespace higs
