// libFuzzer entry point for one parser (compile definition
// HIGS_FUZZ_TARGET = its name in fuzz_targets()). Built only with clang and
// -DHIGS_FUZZ=ON; run e.g. `build-fuzz/bin/fuzz_ply corpus_ply -max_total_time=60`.
// Start-up writes the generated seed files into ./corpus_<name>/, the corpus
// folder to pass on the command line.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz/fuzz_targets.h"

namespace {

const higs::fuzz::FuzzTarget& target() {
  static const higs::fuzz::FuzzTarget t = [] {
    for (auto& x : higs::fuzz::fuzz_targets()) {
      if (x.name == HIGS_FUZZ_TARGET) return x;
    }
    std::fprintf(stderr, "no fuzz target named %s\n", HIGS_FUZZ_TARGET);
    std::abort();
  }();
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string dir = std::string("corpus_") + HIGS_FUZZ_TARGET;
  std::filesystem::create_directories(dir);
  for (size_t i = 0; i < target().seeds.size(); ++i) {
    std::ofstream(dir + "/seed" + std::to_string(i) + target().extension, std::ios::binary) << target().seeds[i];
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/higs_fuzz_" + std::to_string(::getpid()) + target().extension;
  const std::string problem =
      higs::fuzz::run_one(target(), std::string(reinterpret_cast<const char*>(data), size), path);
  if (!problem.empty()) {
    std::fprintf(stderr, "contract violation: %s\n", problem.c_str());
    std::abort();  // libFuzzer records the input as a crash
  }
  return 0;
}
