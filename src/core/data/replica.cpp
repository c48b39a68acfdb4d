#include "core/data/replica.h"

#include <filesystem>

#include "core/data/dataset_util.h"
#include "core/base/error.h"
#include "core/io/image_io.h"
#include "core/io/ply_io.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

bool is_scene(const fs::path& p) {
  return fs::is_directory(p / "results") && fs::exists(p / "traj.txt");
}

}  // namespace

std::string ReplicaDataset::find_scene_dir(const std::string& path) {
  if (is_scene(path)) return path;
  std::vector<std::string> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(path, ec)) {
    if (e.is_directory() && is_scene(e.path())) found.push_back(e.path().string());
  }
  if (found.size() == 1) return found[0];
  if (found.empty()) return "";
  std::string list;
  for (const auto& f : found) list += " '" + f + "'";
  throw Error("replica: '" + path + "' holds several scenes, name one:" + list);
}

ReplicaDataset::ReplicaDataset(const std::string& path, ReplicaOptions options)
    : RgbdFileDataset("replica") {
  if (!fs::is_directory(path)) throw Error("replica: folder '" + path + "' does not exist");
  const std::string scene = find_scene_dir(path);
  if (scene.empty()) {
    throw Error("replica: '" + path + "' has no results/ folder and traj.txt (NICE-SLAM layout)");
  }
  std::string params = options.cam_params_file;
  if (params.empty()) {
    for (const auto& cand : {fs::path(scene) / "cam_params.json",
                             fs::path(scene).parent_path() / "cam_params.json"}) {
      if (fs::exists(cand)) {
        params = cand.string();
        break;
      }
    }
  }
  if (params.empty()) {
    throw Error("replica: no cam_params.json in '" + scene + "' or its parent folder");
  }
  double scale = kDepthScaleReplica;
  camera_ = read_intrinsics_json(params, &scale);
  depth_scale_ = options.depth_scale > 0 ? options.depth_scale : scale;

  const std::string traj = (fs::path(scene) / "traj.txt").string();
  const auto rows = read_number_rows(traj);
  const std::string results = (fs::path(scene) / "results").string();
  for (const auto& d : list_indexed_files(results, "depth", ".png")) {
    const int64_t i = static_cast<int64_t>(entries_.size());
    if (d.number >= static_cast<int64_t>(rows.size())) {
      throw Error("replica: " + frame_context(i, d.path) + " has no pose: '" + traj +
                  "' has " + std::to_string(rows.size()) + " lines");
    }
    const auto& row = rows[static_cast<size_t>(d.number)];
    if (row.size() != 16) {
      throw Error("replica: '" + traj + "' pose line " + std::to_string(d.number + 1) + " has " +
                  std::to_string(row.size()) + " numbers, expected 16 (" +
                  frame_context(i, d.path) + ")");
    }
    RgbdFileEntry e;
    e.depth_path = d.path;
    char name[32];
    std::snprintf(name, sizeof(name), "frame%06lld.jpg", static_cast<long long>(d.number));
    const fs::path rgb = fs::path(results) / name;
    if (fs::exists(rgb)) e.rgb_path = rgb.string();
    e.T_world_cam = validated_pose(matrix_from_row(row, traj, d.number + 1),
                                   traj + "' line '" + std::to_string(d.number + 1), i);
    e.timestamp_s = static_cast<double>(d.number) / 30.0;
    entries_.push_back(std::move(e));
  }
  finish_index(results, true);

  std::string mesh = options.mesh_file;
  if (mesh.empty()) {
    const fs::path dir(scene);
    const std::string name = dir.filename().string();
    for (const auto& cand : {dir / (name + "_mesh.ply"), dir.parent_path() / (name + "_mesh.ply"),
                             dir.parent_path() / (name + ".ply")}) {
      if (fs::exists(cand)) {
        mesh = cand.string();
        break;
      }
    }
  }
  if (!mesh.empty() && mesh != "none") gt_.mesh = read_ply(mesh);
}

}  // namespace higs
