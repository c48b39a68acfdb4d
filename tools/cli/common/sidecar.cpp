#include "cli/common/sidecar.h"

#include <ctime>
#include <filesystem>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/base/fnv_hash.h"
#include "core/base/version.h"

namespace higs::cli {
namespace {

// The command line as typed, from /proc/self/cmdline.
std::string command_line() {
  std::string raw;
  try {
    raw = read_file("/proc/self/cmdline");
  } catch (const Error&) {
    return "higs_train";
  }
  std::string out;
  for (char ch : raw) out += ch == '\0' ? ' ' : ch;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace

Json sidecar_header(const std::string& name, const std::string& weights_path) {
  return {{"name", name},
          {"weights", std::filesystem::path(weights_path).filename().string()},
          {"command", command_line()},
          {"created_utc", utc_now()},
          {"version", version()},
          {"git_commit", git_hash()}};
}

std::string weights_file_hash(const std::string& weights_path) {
  const std::string bytes = read_file(weights_path);
  uint64_t h = kFnv1a64Seed;
  fnv1a64_update(h, bytes.data(), bytes.size());
  return fnv1a64_text(h);
}

std::string write_sidecar(const std::string& weights_path, const Json& sidecar) {
  std::filesystem::path sc(weights_path);
  sc.replace_extension(".json");
  Json j = sidecar;
  j["weights_file_hash"] = weights_file_hash(weights_path);  // ties the pair together
  write_file_atomic(sc.string(), j.dump(2) + "\n");
  return sc.string();
}

}  // namespace higs::cli
