// Every parser on seeded mutations of small valid files (the corpus the
// libFuzzer targets start from), bounded to a few seconds per parser so it
// runs on every CI machine, with or without clang's libFuzzer.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "core/base/memory_budget.h"
#include "fuzz/fuzz_targets.h"
#include "support/test_util.h"

namespace higs::fuzz {
namespace {

// Per parser: at most this many cases and seconds (HIGS_FUZZ_CASES and
// HIGS_FUZZ_SECONDS raise them for a longer campaign).
int64_t env_or(const char* name, int64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoll(v) : fallback;
}
const int64_t kMaxCasesPerTarget = env_or("HIGS_FUZZ_CASES", 5000);
const double kSecondsPerTarget = double(env_or("HIGS_FUZZ_SECONDS", 4));

TEST(FuzzReplay, EveryParserEndsInSuccessOrACleanError) {
  // Parsers bound what they allocate by the file's size; an allocation a
  // lying header asked for would surface as std::bad_alloc or c10::Error
  // (failures below). Size checks that consult the budget use 1 GiB here.
  set_memory_budget_bytes(int64_t(1) << 30);
  const std::string dir = test::temp_dir("fuzz_replay");
  std::printf("  %-20s %8s %9s %9s\n", "parser", "cases", "accepted", "failures");
  for (const FuzzTarget& t : fuzz_targets()) {
    const std::string path = dir + "/input" + t.extension;
    int64_t cases = 0, failures = 0, accepted = 0;
    const auto start = std::chrono::steady_clock::now();
    for (uint64_t i = 0; i < uint64_t(kMaxCasesPerTarget); ++i) {
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > kSecondsPerTarget) break;
      const std::string& seed = t.seeds[i % t.seeds.size()];
      const std::string input = i < t.seeds.size() ? seed : mutate(seed, i * 7919 + 17);
      bool ok = false;
      const std::string problem = run_one(t, input, path, &ok);
      ++cases;
      accepted += ok;
      if (i < t.seeds.size()) {
        EXPECT_TRUE(ok) << t.name << " rejects its valid seed " << i;
      }
      if (!problem.empty()) {
        ++failures;
        if (failures <= 3) ADD_FAILURE() << t.name << " case " << i << ": " << problem;
      }
    }
    std::printf("  %-20s %8lld %9lld %9lld\n", t.name.c_str(), static_cast<long long>(cases),
                static_cast<long long>(accepted), static_cast<long long>(failures));
    EXPECT_EQ(failures, 0) << t.name;
  }
  set_memory_budget_bytes(0);
}

}  // namespace
}  // namespace higs::fuzz
