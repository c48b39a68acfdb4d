#include "cli/common/weights.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <utility>

#include "core/base/error.h"

namespace higs::cli {

namespace {

// The shipped weights folder and what chose it (for error messages).
std::pair<std::filesystem::path, std::string> shipped_weights_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("HIGS_WEIGHTS_DIR"); env && *env) return {fs::path(env), "HIGS_WEIGHTS_DIR"};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot locate the executable to find the weights folder: " + ec.message());
  return {exe.parent_path() / ".." / ".." / "weights", "the executable's location"};
}

// `path` relative to `base` when it lies inside it, else empty.
std::filesystem::path inside(const std::filesystem::path& path, const std::filesystem::path& base) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec).lexically_normal();
  const fs::path root = fs::absolute(base, ec).lexically_normal();
  if (ec) return {};
  const fs::path rel = abs.lexically_relative(root);
  if (rel.empty() || *rel.begin() == "..") return {};
  return rel;
}

}  // namespace

std::string default_weights_path(const std::string& file) {
  namespace fs = std::filesystem;
  const auto [dir, from] = shipped_weights_dir();
  const fs::path path = (dir / file).lexically_normal();
  if (!fs::is_regular_file(path)) {
    throw Error("weights file '" + path.string() + "' (from " + from +
                ") not found; pass its path on the command line (e.g. --decoder FILE) or set "
                "HIGS_WEIGHTS_DIR");
  }
  return path.string();
}

std::string recorded_path(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path cwd = std::filesystem::current_path(ec);
  if (ec) return path;
  if (const auto rel = inside(path, cwd); !rel.empty()) return rel.string();
  // Shipped weights read from another working directory (e.g. build/):
  // recorded as the source tree names them.
  try {
    if (const auto rel = inside(path, shipped_weights_dir().first); !rel.empty()) {
      return (std::filesystem::path("weights") / rel).string();
    }
  } catch (const Error&) {
  }
  return path;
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
