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

std::vector<SdfEncoder> load_sdf_encoders(const std::string& dir, size_t levels) {
  std::vector<SdfEncoder> encoders;
  for (size_t l = 0; l < levels; ++l) {
    const std::string file = "sdf_encoder_l" + std::to_string(l + 1) + ".pt";
    encoders.push_back(load_sdf_encoder(dir.empty() ? default_weights_path(file) : dir + "/" + file));
  }
  return encoders;
}

}  // namespace higs::cli
