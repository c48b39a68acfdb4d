#include "core/data/synth_folder.h"

#include <cstring>
#include <filesystem>

#include "core/data/kitti.h"
#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/geometry/trajectory.h"
#include "core/base/file_util.h"
#include "core/io/image_io.h"
#include "core/io/ply_io.h"
#include "core/base/tensor_check.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'H', 'I', 'G', 'S', 'F', 'E', 'A', 'T'};
constexpr size_t kHeaderBytes = 32;

Eigen::Vector3d vec3(const Json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": expected [x, y, z]");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

template <class T>
T required(const Json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": missing key '" + key + "'");
  try {
    return j[key].get<T>();
  } catch (const std::exception& e) {
    throw Error(where + ": key '" + key + "' has the wrong type (" + j[key].dump() + ")");
  }
}

}  // namespace

void write_feature_table(const std::string& path, const torch::Tensor& table) {
  check_tensor(table, "instance_features", {-1, -1}, torch::kFloat32);
  const auto t = table.cpu().contiguous();
  std::string bytes(kHeaderBytes + static_cast<size_t>(t.numel()) * 4, '\0');
  const uint32_t version = 1, dtype = 0;
  const int64_t rows = t.size(0), cols = t.size(1);
  std::memcpy(&bytes[0], kMagic, 8);
  std::memcpy(&bytes[8], &version, 4);
  std::memcpy(&bytes[12], &dtype, 4);
  std::memcpy(&bytes[16], &rows, 8);
  std::memcpy(&bytes[24], &cols, 8);
  if (t.numel() > 0) std::memcpy(&bytes[kHeaderBytes], t.data_ptr<float>(), t.numel() * 4);
  write_file_atomic(path, bytes);
}

torch::Tensor read_feature_table(const std::string& path) {
  if (!fs::exists(path)) throw Error("feature table '" + path + "' does not exist");
  const std::string bytes = read_file(path);
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    throw Error("'" + path + "' is not a HIGSFEAT feature table");
  }
  uint32_t version = 0, dtype = 0;
  int64_t rows = 0, cols = 0;
  std::memcpy(&version, &bytes[8], 4);
  std::memcpy(&dtype, &bytes[12], 4);
  std::memcpy(&rows, &bytes[16], 8);
  std::memcpy(&cols, &bytes[24], 8);
  if (version != 1 || dtype != 0) {
    throw Error("feature table '" + path + "': unsupported version " + std::to_string(version) +
                " / dtype " + std::to_string(dtype));
  }
  if (rows < 0 || cols < 0 ||
      bytes.size() != kHeaderBytes + static_cast<size_t>(rows * cols) * 4) {
    throw Error("feature table '" + path + "': size " + std::to_string(bytes.size()) +
                " bytes does not match " + std::to_string(rows) + "x" + std::to_string(cols));
  }
  auto t = torch::empty({rows, cols}, torch::kFloat32);
  if (t.numel() > 0) std::memcpy(t.data_ptr<float>(), &bytes[kHeaderBytes], t.numel() * 4);
  return t;
}

Json object_to_json(const ObjectBox& b) {
  return {{"instance_id", b.instance_id}, {"category", b.category}, {"color", b.color},
          {"aabb_min", {b.min.x(), b.min.y(), b.min.z()}},
          {"aabb_max", {b.max.x(), b.max.y(), b.max.z()}}};
}

ObjectBox object_from_json(const Json& j, const std::string& where) {
  ObjectBox b;
  b.instance_id = required<int>(j, "instance_id", where);
  b.category = required<std::string>(j, "category", where);
  b.color = j.value("color", std::string());
  b.min = vec3(required<Json>(j, "aabb_min", where), where + " aabb_min");
  b.max = vec3(required<Json>(j, "aabb_max", where), where + " aabb_max");
  return b;
}

bool SynthFolderDataset::is_synth_folder(const std::string& dir) {
  const fs::path p = fs::path(dir) / "dataset.json";
  if (!fs::exists(p)) return false;
  try {
    return load_json_file(p.string()).value("format", std::string()) == "higs-synth-folder";
  } catch (const Error&) {
    return false;
  }
}

std::string SynthFolderDataset::file(const char* sub, int64_t i, const char* ext) const {
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld%s", static_cast<long long>(i), ext);
  return (fs::path(dir_) / sub / name).string();
}

SynthFolderDataset::SynthFolderDataset(const std::string& dir) : dir_(dir) {
  const std::string meta_file = (fs::path(dir) / "dataset.json").string();
  if (!fs::exists(meta_file)) throw Error("synthdir: '" + dir + "' has no dataset.json");
  const Json meta = load_json_file(meta_file);
  const std::string where = "'" + meta_file + "'";
  if (meta.value("format", std::string()) != "higs-synth-folder") {
    throw Error("synthdir: " + where + " is not a higs-synth-folder dataset");
  }
  const int version = required<int>(meta, "version", where);
  if (version != kSynthFolderVersion) {
    throw Error("synthdir: " + where + " has format version " + std::to_string(version) +
                ", this build reads version " + std::to_string(kSynthFolderVersion));
  }
  frames_ = required<int64_t>(meta, "frames", where);
  sensor_ = meta.value("sensor", std::string("rgbd")) == "lidar" ? SensorKind::kLidar
                                                                 : SensorKind::kRgbd;
  depth_scale_ = meta.value("depth_scale", 1000.0);
  instance_offset_ = meta.value("instance_png_offset", kInstancePngOffset);
  features_mode_ = meta.value("features", std::string("none"));
  info_ = meta.value("info", Json::object());
  if (sensor_ == SensorKind::kRgbd) {
    camera_ = read_intrinsics_json((fs::path(dir) / "intrinsics.json").string());
  }
  if (features_mode_ == "shared") {
    shared_features_ = read_feature_table((fs::path(dir) / "features.bin").string());
  }

  const std::string poses_file = (fs::path(dir) / "poses.txt").string();
  const Trajectory poses = read_tum_trajectory(poses_file);
  if (static_cast<int64_t>(poses.size()) != frames_) {
    throw Error("synthdir: '" + poses_file + "' has " + std::to_string(poses.size()) +
                " poses, dataset.json says " + std::to_string(frames_) + " frames");
  }
  for (int64_t i = 0; i < frames_; ++i) {
    timestamps_.push_back(poses.timestamps_s[size_t(i)]);
    gt_.T_world_sensor.push_back(validated_pose(poses.T_world_sensor[size_t(i)], poses_file, i));
  }
  const fs::path odometry_file = fs::path(dir) / "odometry.txt";
  if (fs::exists(odometry_file)) {
    const Trajectory odom = read_tum_trajectory(odometry_file.string());
    if (static_cast<int64_t>(odom.size()) != frames_) {
      throw Error("synthdir: '" + odometry_file.string() + "' has " + std::to_string(odom.size()) +
                  " poses, dataset.json says " + std::to_string(frames_) + " frames");
    }
    for (int64_t i = 0; i < frames_; ++i) {
      odometry_.push_back(validated_pose(odom.T_world_sensor[size_t(i)], odometry_file.string(), i));
    }
  }
  const fs::path objects = fs::path(dir) / "objects.json";
  if (fs::exists(objects)) {
    const Json arr = load_json_file(objects.string());
    for (size_t k = 0; k < arr.size(); ++k) {
      gt_.objects.push_back(
          object_from_json(arr[k], "'" + objects.string() + "' object " + std::to_string(k)));
    }
  }
  const fs::path mesh = fs::path(dir) / "mesh.ply";
  if (fs::exists(mesh)) gt_.mesh = read_ply(mesh.string());
  const fs::path utt = fs::path(dir) / "utterances.json";
  if (fs::exists(utt)) utterances_ = synth::read_utterances_json(utt.string());
}

torch::Tensor SynthFolderDataset::scene_ids(int64_t i) const {
  check_frame_index(i, frames_, "synthdir '" + dir_ + "'");
  const std::string f = file("labels", i, ".png");
  require_file(f, i);
  return read_instance_png(f, instance_offset_, camera_.width, camera_.height);
}

Frame SynthFolderDataset::frame(int64_t i) const {
  check_frame_index(i, frames_, "synthdir '" + dir_ + "'");
  Frame f;
  f.index = i;
  f.timestamp_s = timestamps_[static_cast<size_t>(i)];
  f.sensor = sensor_;
  f.T_world_sensor = gt_.T_world_sensor[static_cast<size_t>(i)];
  try {
    if (sensor_ == SensorKind::kLidar) {
      f.source = file("points", i, ".bin");
      f.points = read_kitti_bin(f.source).slice(1, 0, 3).contiguous();
      return f;
    }
    f.camera = camera_;
    f.source = file("depth", i, ".png");
    require_file(f.source, i);
    f.depth = read_depth_png(f.source, depth_scale_, -1, camera_.width, camera_.height);
    const std::string rgb = file("rgb", i, ".png");
    if (fs::exists(rgb)) f.rgb = read_rgb(rgb, camera_.width, camera_.height);
    const std::string inst = file("instance", i, ".png");
    if (fs::exists(inst)) {
      f.instance = read_instance_png(inst, instance_offset_, camera_.width, camera_.height);
    }
    if (features_mode_ == "shared") f.instance_features = shared_features_.clone();
    if (features_mode_ == "per_frame") f.instance_features = read_feature_table(file("features", i, ".bin"));
  } catch (const Error& e) {
    throw Error("synthdir frame " + std::to_string(i) + ": " + e.what());
  }
  return f;
}

}  // namespace higs
