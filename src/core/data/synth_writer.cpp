// write_synth_folder: one pass over the dataset's frames (a synthetic frame is
// rendered once), images written as they come, metadata at the end.
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/data/kitti.h"
#include "core/data/synth_dataset.h"
#include "core/data/synth_folder.h"
#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/geometry/trajectory.h"
#include "core/base/file_util.h"
#include "core/io/image_io.h"
#include "core/io/ply_io.h"
#include "core/base/progress.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

std::string frame_file(const std::string& dir, const char* sub, int64_t i, const char* ext) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld%s", static_cast<long long>(i), ext);
  return (fs::path(dir) / sub / name).string();
}

bool same_camera(const PinholeCamera& a, const PinholeCamera& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy;
}

// Feature tables: one shared file while every frame carries the same table,
// per-frame files from the first frame that differs on (earlier frames are
// back-filled with the shared table, so a single pass suffices).
class FeatureSink {
 public:
  explicit FeatureSink(std::string dir) : dir_(std::move(dir)) {}
  void add(int64_t i, const torch::Tensor& table) {
    if (!table.defined()) {
      if (mode_ != "none") throw Error("synth folder: frame " + std::to_string(i) +
                                       " lacks instance_features that earlier frames have");
      if (i > 0) seen_without_ = true;
      return;
    }
    if (seen_without_) throw Error("synth folder: frame " + std::to_string(i) +
                                   " has instance_features but earlier frames do not");
    if (mode_ == "none") {
      first_ = table.cpu().contiguous();
      mode_ = "shared";
    } else if (mode_ == "shared" && !(table.sizes() == first_.sizes() && torch::equal(table.cpu(), first_))) {
      for (int64_t k = 0; k < i; ++k) write_feature_table(frame_file(dir_, "features", k, ".bin"), first_);
      mode_ = "per_frame";
    }
    if (mode_ == "per_frame") write_feature_table(frame_file(dir_, "features", i, ".bin"), table);
    dim_ = table.size(1);
  }
  void finish() {
    if (mode_ == "shared") write_feature_table((fs::path(dir_) / "features.bin").string(), first_);
  }
  const std::string& mode() const { return mode_; }
  int64_t dim() const { return dim_; }

 private:
  std::string dir_;
  std::string mode_ = "none";
  torch::Tensor first_;
  int64_t dim_ = 0;
  bool seen_without_ = false;
};

}  // namespace

void write_synth_folder(const Dataset& ds, const std::string& dir,
                        const SynthFolderContent& content) {
  const int64_t n = ds.size();
  if (n <= 0) throw Error("synth folder: dataset '" + ds.name() + "' has no frames");
  make_dirs(dir);
  const bool lidar = ds.sensor() == SensorKind::kLidar;
  FeatureSink features(dir);
  PinholeCamera camera;
  bool any_rgb = false, any_instance = false;
  // The synthetic world also knows each pixel's scene id (object or background).
  const auto* synth_ds = dynamic_cast<const SynthDataset*>(&ds);
  const bool labels = synth_ds && synth_ds->config().features;
  Trajectory poses;
  Progress progress("writing " + dir, n);
  for (int64_t i = 0; i < n; ++i) {
    torch::Tensor scene_ids;
    const Frame f = labels ? synth_ds->frame(i, &scene_ids, nullptr) : ds.frame(i);
    if (labels) write_instance_png(frame_file(dir, "labels", i, ".png"), scene_ids, kInstancePngOffset);
    const std::string where = "synth folder: frame " + std::to_string(i) + " of '" + ds.name() + "'";
    if (lidar) {
      if (!f.points.defined()) throw Error(where + " has no points");
      write_kitti_bin(frame_file(dir, "points", i, ".bin"), f.points);
    } else {
      if (!f.depth.defined()) throw Error(where + " has no depth");
      if (i == 0) camera = f.camera;
      if (!same_camera(camera, f.camera)) throw Error(where + " has another camera than frame 0");
      write_depth_png(frame_file(dir, "depth", i, ".png"), f.depth, kDepthScaleMm);
      if (f.rgb.defined()) {
        write_rgb(frame_file(dir, "rgb", i, ".png"), f.rgb);
        any_rgb = true;
      }
      if (f.instance.defined()) {
        write_instance_png(frame_file(dir, "instance", i, ".png"), f.instance, kInstancePngOffset);
        any_instance = true;
      }
      features.add(i, f.instance_features);
    }
    poses.timestamps_s.push_back(f.timestamp_s);
    poses.T_world_sensor.push_back(validated_pose(f.T_world_sensor, f.source.empty() ? ds.name() : f.source, i));
    progress.advance();
  }
  progress.finish();
  features.finish();
  write_tum_trajectory((fs::path(dir) / "poses.txt").string(), poses);
  if (const auto* odom = ds.odometry(); odom && int64_t(odom->size()) == n) {
    Trajectory o;
    o.timestamps_s = poses.timestamps_s;
    o.T_world_sensor = *odom;
    write_tum_trajectory((fs::path(dir) / "odometry.txt").string(), o);
  }
  if (!lidar) write_intrinsics_json((fs::path(dir) / "intrinsics.json").string(), camera);

  const GroundTruth* gt = ds.ground_truth();
  Json objects = Json::array();
  if (gt) {
    for (const auto& b : gt->objects) objects.push_back(object_to_json(b));
    if (gt->mesh) write_ply((fs::path(dir) / "mesh.ply").string(), *gt->mesh);
  }
  write_file_atomic((fs::path(dir) / "objects.json").string(), objects.dump(2) + "\n");
  synth::write_utterances_json((fs::path(dir) / "utterances.json").string(), content.utterances);

  Json meta = {{"format", "higs-synth-folder"},
               {"version", kSynthFolderVersion},
               {"frames", n},
               {"sensor", lidar ? "lidar" : "rgbd"},
               {"depth_scale", kDepthScaleMm},
               {"instance_png_offset", kInstancePngOffset},
               {"rgb", any_rgb},
               {"instance", any_instance},
               {"labels", labels},
               {"features", features.mode()},
               {"feature_dim", features.dim()},
               {"source", ds.name()},
               {"info", content.info}};
  // dataset.json last: its presence marks a complete folder.
  write_file_atomic((fs::path(dir) / "dataset.json").string(), meta.dump(2) + "\n");
}

}  // namespace higs
