#include "cli/common/weights.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "core/base/error.h"

namespace higs::cli {

std::string default_weights_path(const std::string& file) {
  namespace fs = std::filesystem;
  fs::path dir;
  std::string from;
  if (const char* env = std::getenv("HIGS_WEIGHTS_DIR"); env && *env) {
    dir = env;
    from = "HIGS_WEIGHTS_DIR";
  } else {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw Error("cannot locate the executable to find weights/" + file + ": " + ec.message());
    dir = exe.parent_path() / ".." / ".." / "weights";
    from = "the executable's location";
  }
  const fs::path path = (dir / file).lexically_normal();
  if (!fs::is_regular_file(path)) {
    throw Error("weights file '" + path.string() + "' (from " + from +
                ") not found; pass its path on the command line (e.g. --decoder FILE) or set "
                "HIGS_WEIGHTS_DIR");
  }
  return path.string();
}

std::string recorded_path(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec).lexically_normal();
  const fs::path cwd = fs::current_path(ec);
  if (ec) return path;
  const fs::path rel = abs.lexically_relative(cwd);
  if (rel.empty() || *rel.begin() == "..") return path;
  return rel.string();
}

std::string sdf_encoder_dir_or_shipped(const std::string& dir, size_t levels) {
  if (!dir.empty()) return dir;
  std::string shipped;
  for (size_t l = 0; l < levels; ++l) {
    shipped = std::filesystem::path(default_weights_path(sdf_encoder_file_name(l))).parent_path().string();
  }
  return shipped;
}

}  // namespace higs::cli
