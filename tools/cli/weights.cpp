#include "cli/weights.h"

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "core/error.h"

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

}  // namespace higs::cli
