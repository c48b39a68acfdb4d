// Helpers shared by the tests: where the shared real data lives, and a skip
// when it is absent (a user's machine has no such folder).
#pragma once
#include <gtest/gtest.h>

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

}  // namespace higs::test

// Skips the current test when a shared dataset folder is absent.
#define HIGS_REQUIRE_DATA(var, sub)                                              \
  const std::string var = ::higs::test::data_path(sub);                          \
  if (var.empty()) GTEST_SKIP() << "shared data '" << sub << "' not found under " \
                                << ::higs::test::data_dir() << " (set HIGS_DATA_DIR)"
