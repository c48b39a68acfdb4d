#include "core/data/open_dataset.h"

#include <filesystem>

#include "core/data/seven_scenes.h"
#include "core/data/kitti.h"
#include "core/data/replica.h"
#include "core/data/scannet.h"
#include "core/data/synth_dataset.h"
#include "core/data/synth_folder.h"
#include "core/data/tum.h"
#include "core/base/error.h"

namespace higs {
namespace fs = std::filesystem;
namespace {

// The spec kinds in one line, for errors (the executables' --help lists them
// with their layouts, dataset_spec_help()).
constexpr const char* kSpecList =
    "accepted: synth:SEED[:FRAMES], synthdir:PATH, tum:PATH, scannet:PATH, replica:PATH, 7scenes:PATH, "
    "kitti:PATH, or the PATH of a folder in one of these layouts (see 'higs_infer map --help')";


bool has_ext(const fs::path& dir, const std::string& ext) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ext) return true;
  }
  return false;
}

// Detection may meet a folder that is ambiguous for one loader (it throws
// listing the choices); treat that as "this format" and let the loader report.
template <class F>
bool detects(F&& find) {
  try {
    return !find().empty();
  } catch (const Error&) {
    return true;
  }
}

int64_t parse_count(const std::string& s, const std::string& spec, const char* what) {
  try {
    size_t used = 0;
    const long long v = std::stoll(s, &used);
    if (used == s.size() && v >= 0) return v;
  } catch (const std::exception&) {
  }
  throw Error("dataset spec '" + spec + "': " + what + " '" + s +
              "' is not a non-negative integer; " + kSpecList);
}

}  // namespace

std::optional<SynthSpec> parse_synth_spec(const std::string& spec) {
  if (spec.rfind("synth:", 0) != 0) return std::nullopt;
  const std::string rest = spec.substr(6);
  const auto colon = rest.find(':');
  SynthSpec s;
  s.seed = static_cast<uint64_t>(parse_count(rest.substr(0, colon), spec, "SEED"));
  if (colon != std::string::npos) {
    s.frames = parse_count(rest.substr(colon + 1), spec, "FRAMES");
    if (s.frames <= 0) throw Error("dataset spec '" + spec + "': FRAMES must be > 0");
  }
  return s;
}

std::string dataset_spec_help() {
  return "accepted dataset specs:\n"
         "  synth:SEED[:FRAMES]  in-memory synthetic scene (default 100 frames)\n"
         "  synthdir:PATH        folder written by 'higs_infer synth'\n"
         "  tum:PATH             TUM RGB-D (rgb.txt, depth.txt, groundtruth.txt)\n"
         "  scannet:PATH         ScanNet export (color/ depth/ pose/ intrinsic/)\n"
         "  replica:PATH         Replica, NICE-SLAM layout (results/, traj.txt, cam_params.json)\n"
         "  7scenes:PATH         7-Scenes / 3DMatch (frame-NNNNNN.depth.png, .pose.txt)\n"
         "  kitti:PATH           KITTI-style LiDAR (velodyne/*.bin or *.ply, poses.txt, calib.txt)\n"
         "  PATH                 a folder of one of these formats (detected)";
}

std::string detect_dataset_format(const std::string& path) {
  const fs::path p(path);
  if (!fs::is_directory(p)) return "";
  if (SynthFolderDataset::is_synth_folder(path)) return "synthdir";
  if (fs::exists(p / "depth.txt") && fs::exists(p / "rgb.txt")) return "tum";
  if (fs::is_directory(p / "depth") && fs::is_directory(p / "pose") &&
      fs::is_directory(p / "intrinsic"))
    return "scannet";
  if (detects([&] { return ReplicaDataset::find_scene_dir(path); })) return "replica";
  if (detects([&] { return SevenScenesDataset::find_sequence_dir(path); })) return "7scenes";
  if (fs::is_directory(p / "velodyne") || has_ext(p, ".bin") || has_ext(p, ".ply")) return "kitti";
  return "";
}

std::unique_ptr<Dataset> open_dataset(const std::string& spec) {
  const auto colon = spec.find(':');
  std::string kind = colon == std::string::npos ? "" : spec.substr(0, colon);
  std::string rest = colon == std::string::npos ? spec : spec.substr(colon + 1);
  static const char* kKinds[] = {"synth", "synthdir", "tum", "scannet", "replica", "7scenes", "kitti"};
  bool known = false;
  for (const char* k : kKinds) known = known || kind == k;
  if (!known) {  // a bare path (which may itself contain ':')
    kind.clear();
    rest = spec;
  }
  if (spec.empty()) throw Error(std::string("empty dataset spec; ") + kSpecList);

  if (const auto synth = parse_synth_spec(spec)) {
    SynthDatasetConfig o;
    o.seed = synth->seed;
    if (synth->frames > 0) o.frames = synth->frames;
    return std::make_unique<SynthDataset>(o);
  }
  if (kind.empty()) {
    if (!fs::exists(rest)) {
      throw Error("dataset '" + spec + "': no such folder; " + kSpecList);
    }
    kind = detect_dataset_format(rest);
    if (kind.empty()) {
      throw Error("dataset folder '" + rest + "': format not recognised; " + kSpecList);
    }
  }
  if (rest.empty()) throw Error("dataset spec '" + spec + "' lacks a PATH; " + kSpecList);
  if (kind == "synthdir") return std::make_unique<SynthFolderDataset>(rest);
  if (kind == "tum") return std::make_unique<TumDataset>(rest);
  if (kind == "scannet") return std::make_unique<ScanNetDataset>(rest);
  if (kind == "replica") return std::make_unique<ReplicaDataset>(rest);
  if (kind == "7scenes") return std::make_unique<SevenScenesDataset>(rest);
  return std::make_unique<KittiLidarDataset>(rest);
}

}  // namespace higs
