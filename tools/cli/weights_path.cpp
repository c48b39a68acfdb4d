#include "cli/weights_path.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/error.h"

namespace higs::cli {

std::string find_weights(const std::string& name) {
  namespace fs = std::filesystem;
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("HIGS_WEIGHTS_DIR"); env && *env) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path() / ".." / ".." / "weights");
  dirs.push_back(fs::current_path(ec) / "weights");
  std::string searched;
  for (const auto& d : dirs) {
    const fs::path p = d / name;
    if (fs::is_regular_file(p, ec)) return fs::weakly_canonical(p, ec).string();
    searched += (searched.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  throw Error("weights file '" + name + "' not found (searched " + searched +
              "); set HIGS_WEIGHTS_DIR, pass the file explicitly, or train it with "
              "'higs_train decoder --feature sdf'");
}

}  // namespace higs::cli
