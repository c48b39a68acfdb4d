#include "core/data/synth_dataset.h"

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/base/memory_budget.h"
#include "core/synth/mesh.h"

namespace higs {

SynthDatasetConfig SynthDatasetConfig::from_json(const Json& j, const std::string& path) {
  SynthDatasetConfig c;
  ConfigReader r(j, path);
  r.get("seed", c.seed);
  r.get("frames", c.frames);
  r.get("features", c.features);
  r.get("utterances", c.utterances);
  r.section("scene", c.scene);
  r.section("trajectory", c.trajectory);
  r.section("render", c.render);
  r.section("semantics", c.semantics);
  r.section("referring", c.referring);
  r.section("odometry", c.odometry);
  r.finish();
  c.validate(path);
  return c;
}

Json SynthDatasetConfig::to_json() const {
  Json traj = trajectory.to_json();
  traj["num_poses"] = frames;  // what is actually used
  return Json{{"seed", seed},
              {"frames", frames},
              {"features", features},
              {"utterances", utterances},
              {"scene", scene.to_json()},
              {"trajectory", traj},
              {"render", render.to_json()},
              {"semantics", semantics.to_json()},
              {"referring", referring.to_json()},
              {"odometry", odometry.to_json()}};
}

void SynthDatasetConfig::validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  config_require(frames > 0, p + "frames", "must be > 0", frames);
  scene.validate(p + "scene");
  render.validate(p + "render");
  semantics.validate(p + "semantics");
  referring.validate(p + "referring");
  odometry.validate(p + "odometry");
}

SynthDataset::SynthDataset(const SynthDatasetConfig& config) : config_(config) {
  config_.validate("synth");
  // Poses, ground truth and odometry are generated for every frame up front.
  require_memory(double(config_.frames) * 512.0, "synth.frames (--dataset synth:SEED:FRAMES) = " +
                 std::to_string(config_.frames), "poses, ground truth and odometry at 512 B per frame");
  config_.trajectory.num_poses = static_cast<int>(config_.frames);
  config_.trajectory.validate("synth.trajectory");
  scene_ = synth::generate_indoor_scene(config_.seed, config_.scene);
  trajectory_ = synth::generate_trajectory(scene_, config_.trajectory, config_.seed);
  renderer_ = std::make_unique<synth::RgbdRenderer>(scene_, config_.render);
  if (config_.features) table_ = std::make_unique<synth::SemanticTable>(config_.semantics);

  gt_.T_world_sensor = trajectory_.T_world_cam;
  gt_.mesh = synth::scene_mesh(scene_);
  odometry_ = synth::simulate_odometry(gt_.T_world_sensor, config_.odometry);
  for (const auto& o : scene_.objects) {
    gt_.objects.push_back({o.instance_id, o.category, o.color, o.aabb_min, o.aabb_max});
  }
  utterances_.scene_seed = config_.seed;
  if (config_.utterances) utterances_.utterances = synth::generate_utterances(scene_, config_.referring);
}

Frame SynthDataset::frame(int64_t i) const { return frame(i, nullptr, nullptr); }

Frame SynthDataset::frame(int64_t i, torch::Tensor* scene_ids, std::vector<int>* row_ids) const {
  check_frame_index(i, size(), "synth:" + std::to_string(config_.seed));
  const size_t k = static_cast<size_t>(i);
  Frame f = renderer_->render(trajectory_.T_world_cam[k], i, trajectory_.timestamps_s[k]);
  if (scene_ids) *scene_ids = f.instance;
  if (table_) {
    synth::FrameSemantics sem = synth::frame_semantics(*table_, scene_, f.instance, i, f.source);
    f.instance = sem.instance;
    f.instance_features = sem.instance_features;
    f.instance_ids = sem.row_ids;
    if (row_ids) *row_ids = sem.row_ids;
  }
  return f;
}

}  // namespace higs
