// Helpers shared by the tests: where the shared real data lives, and a skip
// when it is absent (a user's machine has no such folder).
#pragma once
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace higs::test {

// HIGS_DATA_DIR, else ../shared/data beside the source tree.
inline std::string data_dir() {
  if (const char* d = std::getenv("HIGS_DATA_DIR"); d && *d) return d;
  return std::string(HIGS_SOURCE_DIR) + "/../shared/data";
}

// Path of a dataset folder under data_dir(), or "" when it does not exist.
inline std::string data_path(const std::string& sub) {
  const std::string p = data_dir() + "/" + sub;
  return std::filesystem::exists(p) ? p : std::string();
}

// A fresh temporary folder for one test.
inline std::string temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("higs_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line, capturing its output and exit code.
inline CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), pipe)) > 0) r.output.append(buf, n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Path of a built executable (build/bin/<name>).
inline std::string bin(const std::string& name) { return std::string(HIGS_BIN_DIR) + "/" + name; }

}  // namespace higs::test

// Skips the current test when a shared dataset folder is absent.
#define HIGS_REQUIRE_DATA(var, sub)                                              \
  const std::string var = ::higs::test::data_path(sub);                          \
  if (var.empty()) GTEST_SKIP() << "shared data '" << sub << "' not found under " \
                                << ::higs::test::data_dir() << " (set HIGS_DATA_DIR)"
