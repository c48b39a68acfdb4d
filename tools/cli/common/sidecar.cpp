#include "cli/common/sidecar.h"

#include <ctime>
#include <cstdio>
#include <filesystem>

#include "core/base/clock.h"
#include "core/base/error.h"
#include "core/base/file_util.h"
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
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + buf;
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
