// Output safety for the executables: an output never overwrites an input,
// an unwritable output fails before any work, and a folder of outputs
// (map.higs + mesh.ply + metrics.json + ...) appears all at once or not at
// all: it is written into a staging folder beside the target and swapped
// into place at the end, so a crash leaves the old outputs or the new ones,
// never a mix. Temporaries left by crashed runs are removed on the next run.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace higs {

// Throws higs::Error when `out` is the same file as one of `inputs`
// ({flag, path} pairs; existing files compared by identity, others by
// normalised path). Empty paths are ignored.
void require_output_not_input(const std::string& out_flag, const std::string& out,
                              const std::vector<std::pair<std::string, std::string>>& inputs);

// Checks, before any work, that a file can be created at `path`: creates the
// parent folder, writes and removes a probe file. Refuses an existing folder.
void require_writable_file(const std::string& flag, const std::string& path);

// Both checks, for an output file a command is about to compute.
void require_output_file(const std::string& flag, const std::string& path,
                         const std::vector<std::pair<std::string, std::string>>& inputs);

// Removes temporaries of our own next to `path` that crashed runs left:
// "<name>.tmp-<pid>-*" files and ".<name>.partial-<pid>" / ".<name>.old-<pid>"
// folders whose process is gone, and older "<name>.tmp<digits>" files that
// are over an hour old. Never throws.
void remove_stale_temporaries(const std::string& path);

// Name of the marker file every staged output folder carries.
constexpr const char* kOutputMarker = ".higs-output";

class StagedFolder {
 public:
  // The target may be missing, an empty folder, or a folder a higs command
  // wrote before (it holds the marker, or a config.json from older
  // releases); anything else is refused, so a mistyped --out never replaces
  // a user's folder. Creates the staging folder now (failing early when the
  // parent is not writable). `inputs` ({flag, path}) must not lie inside the
  // target, since the swap would remove them.
  StagedFolder(std::string flag, std::string target,
               const std::vector<std::pair<std::string, std::string>>& inputs = {});
  ~StagedFolder();  // removes the staging folder unless committed
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  const std::string& path() const { return staging_; }   // write here
  const std::string& target() const { return target_; }  // where it will be
  std::string staged(const std::string& name) const;     // path()/name
  std::string final(const std::string& name) const;      // target()/name

  // Writes the marker and swaps the staging folder into place (atomic on
  // Linux; the old folder is removed afterwards). Throws higs::Error.
  void commit();

 private:
  std::string flag_, target_, staging_;
  bool committed_ = false;
};

}  // namespace higs
