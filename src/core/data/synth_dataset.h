// The synthetic world as a Dataset (docs/ARCHITECTURE.md): a seeded indoor scene,
// a camera trajectory through it, RGB-D frames rendered on demand in frame(i)
// with per-mask vision-language features, and the ground truth (poses, mesh,
// object boxes) plus referring expressions.
#pragma once
#include <memory>
#include <string>

#include "core/base/config.h"
#include "core/data/dataset.h"
#include "core/synth/referring.h"
#include "core/synth/render.h"
#include "core/synth/scene.h"
#include "core/synth/semantics.h"
#include "core/synth/odometry.h"
#include "core/synth/trajectory.h"

namespace higs {

struct SynthDatasetConfig {
  uint64_t seed = 0;      // scene, trajectory and noise seed
  int64_t frames = 100;   // replaces trajectory.num_poses
  bool features = true;   // per-mask 768-d features (instance + instance_features)
  bool utterances = true; // referring expressions for the scene
  synth::IndoorSceneConfig scene;
  synth::TrajectoryConfig trajectory;
  synth::RgbdRenderConfig render;
  synth::SemanticConfig semantics;
  synth::ReferringConfig referring;
  synth::OdometryConfig odometry;  // the dataset's drifting odometry (odometry())

  static SynthDatasetConfig from_json(const Json& j, const std::string& path);
  Json to_json() const;
  void validate(const std::string& path) const;  // throws higs::Error
};

class SynthDataset : public Dataset {
 public:
  explicit SynthDataset(const SynthDatasetConfig& config);
  std::string name() const override { return "synth"; }
  int64_t size() const override { return config_.frames; }
  SensorKind sensor() const override { return SensorKind::kRgbd; }
  // depth [H,W] float32 m (noisy), rgb [H,W,3] uint8; with features:
  // instance [H,W] int32 = row of instance_features [K,D] float32 (-1 none);
  // without: instance = scene ids (objects >= 0, background < 0).
  Frame frame(int64_t i) const override;
  // As frame(i); `scene_ids` (if given) gets the renderer's [H,W] int32 scene
  // ids and `row_ids` the scene id of each instance_features row.
  Frame frame(int64_t i, torch::Tensor* scene_ids, std::vector<int>* row_ids) const;
  const GroundTruth* ground_truth() const override { return &gt_; }
  // Simulated from the ground-truth poses (core/synth/odometry.h, config.odometry).
  const std::vector<Eigen::Matrix4d>* odometry() const override { return &odometry_; }

  const synth::IndoorScene& scene() const { return scene_; }
  const synth::UtteranceSet& utterances() const { return utterances_; }
  const SynthDatasetConfig& config() const { return config_; }

 private:
  SynthDatasetConfig config_;
  synth::IndoorScene scene_;
  synth::Trajectory trajectory_;
  std::unique_ptr<synth::RgbdRenderer> renderer_;
  std::unique_ptr<synth::SemanticTable> table_;
  GroundTruth gt_;
  std::vector<Eigen::Matrix4d> odometry_;
  synth::UtteranceSet utterances_;
};

}  // namespace higs
