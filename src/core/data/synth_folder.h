// The synthetic-world dataset folder: what `higs_infer synth` writes and
// `synthdir:PATH` reads back. Any Dataset can be written this way.
//
//   dataset.json        {"format": "higs-synth-folder", "version": 1, "frames": N,
//                        "sensor": "rgbd"|"lidar", "depth_scale": 1000,
//                        "instance_png_offset": 16, "features": "none"|"shared"|"per_frame",
//                        "feature_dim": D, "info": {...generator settings...}}
//   intrinsics.json     {"width","height","fx","fy","cx","cy"} (RGB-D)
//   poses.txt           TUM format, one line per frame:
//                        "timestamp tx ty tz qx qy qz qw" = T_world_sensor
//   odometry.txt        optional, same format: the dataset's own (drifting)
//                        odometry, one line per frame (Dataset::odometry())
//   depth/NNNNNN.png    16-bit, millimetres (value = round(depth_m * 1000)), 0 = invalid
//   rgb/NNNNNN.png      8-bit RGB (when frames have colour)
//   instance/NNNNNN.png 16-bit, value = instance + 16 (so -1 "none" = 15 and
//                        background classes -2..-4 survive; 0 = id -16); with
//                        features, instance = row of the frame's feature table
//   labels/NNNNNN.png   synthetic world only: scene id per pixel (object id >= 0,
//                        wall -2, floor -3, ceiling -4, no hit -1), same encoding
//   features.bin        per-instance feature table, row k = features of id k
//                        ("shared": one table for all frames), or
//   features/NNNNNN.bin one table per frame ("per_frame"); binary layout:
//                        8 bytes "HIGSFEAT", uint32 version 1, uint32 dtype 0
//                        (float32), int64 rows K, int64 cols D, then K*D float32
//                        little-endian row-major (numpy: np.fromfile(f, '<f4',
//                        offset=32).reshape(K, D))
//   points/NNNNNN.bin   LiDAR frames: KITTI .bin (float32 x,y,z,0)
//   objects.json        [{"instance_id","category","color","aabb_min":[x,y,z],
//                        "aabb_max":[x,y,z]}] world frame
//   mesh.ply            ground-truth mesh (binary little-endian PLY), when known
//   utterances.json     referring expressions, synth::write_utterances_json's format:
//                        {"format": "higs-utterances", "version": 1, "scene_seed": S,
//                         "utterances": [{"text","relation","target_id","anchor_ids","split"}]}
#pragma once
#include <string>
#include <vector>

#include "core/base/config.h"
#include "core/data/dataset.h"
#include "core/synth/referring.h"
#include "core/synth/types.h"

namespace higs {

constexpr int kSynthFolderVersion = 1;

// table: [K,D] float32 -> the binary layout above. Written atomically.
void write_feature_table(const std::string& path, const torch::Tensor& table);
// -> [K,D] float32; throws naming the file on a bad magic, version or size.
torch::Tensor read_feature_table(const std::string& path);

Json object_to_json(const ObjectBox& box);
ObjectBox object_from_json(const Json& j, const std::string& where);

struct SynthFolderContent {
  synth::UtteranceSet utterances;  // scene_seed + utterances, written when non-empty
  Json info = Json::object();  // generator settings recorded in dataset.json
};

// Writes every frame of `ds` (+ its ground truth: objects, mesh) into `dir`.
// RGB-D frames must share one camera. Throws higs::Error on write failure or
// inconsistent frames (naming the frame).
void write_synth_folder(const Dataset& ds, const std::string& dir,
                        const SynthFolderContent& content = {});

class SynthFolderDataset : public Dataset {
 public:
  explicit SynthFolderDataset(const std::string& dir);
  std::string name() const override { return "synthdir"; }
  int64_t size() const override { return frames_; }
  SensorKind sensor() const override { return sensor_; }
  // depth [H,W] float32 m, rgb [H,W,3] uint8, instance [H,W] int32,
  // instance_features [K,D] float32 (RGB-D); points [N,3] float32 (LiDAR).
  Frame frame(int64_t i) const override;
  const GroundTruth* ground_truth() const override { return &gt_; }
  const std::vector<Eigen::Matrix4d>* odometry() const override {
    return odometry_.empty() ? nullptr : &odometry_;
  }

  const std::vector<synth::Utterance>& utterances() const { return utterances_.utterances; }
  uint64_t scene_seed() const { return utterances_.scene_seed; }
  const PinholeCamera& camera() const { return camera_; }
  const Json& info() const { return info_; }
  // Scene ids [H,W] int32 of frame i from labels/ (throws when the folder has none).
  torch::Tensor scene_ids(int64_t i) const;
  // True when a folder holds a dataset.json of this format.
  static bool is_synth_folder(const std::string& dir);

 private:
  std::string file(const char* sub, int64_t i, const char* ext) const;
  std::string dir_;
  int64_t frames_ = 0;
  SensorKind sensor_ = SensorKind::kRgbd;
  PinholeCamera camera_;
  double depth_scale_ = 1000.0;
  int instance_offset_ = 16;
  std::string features_mode_ = "none";
  torch::Tensor shared_features_;
  std::vector<double> timestamps_;
  GroundTruth gt_;
  std::vector<Eigen::Matrix4d> odometry_;
  synth::UtteranceSet utterances_;
  Json info_;
};

}  // namespace higs
