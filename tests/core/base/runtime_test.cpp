// Process settings: the allocator tuning applies on glibc and the thread
// count follows the request.
#include "core/base/runtime.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <thread>

#if defined(HIGS_LINKED_JEMALLOC)
#include <jemalloc/jemalloc.h>
#endif

namespace higs {
namespace {

// AddressSanitizer replaces malloc, so glibc's mallopt tuning does not apply.
#if defined(__SANITIZE_ADDRESS__)
#define HIGS_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HIGS_ASAN 1
#endif
#endif

TEST(Runtime, ConfiguresTheAllocatorAndThreads) {
#if defined(__GLIBC__) && !defined(HIGS_ASAN)
  EXPECT_TRUE(configure_allocator());
  EXPECT_TRUE(configure_allocator());  // idempotent
#endif
  EXPECT_EQ(configure_threads(1), 1);
  EXPECT_EQ(configure_threads(0), static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  // Tensors still allocate and free normally under the tuned allocator.
  for (int i = 0; i < 3; ++i) EXPECT_EQ(torch::ones({1 << 22}).sum().item<float>(), float(1 << 22));
}

// The build links jemalloc into every executable unless told otherwise
// (HIGS_ALLOCATOR); check that it serves malloc here with the project's
// options (cmake/jemalloc_conf.c) in effect.
TEST(Runtime, ReportsTheAllocatorTheBuildLinked) {
#if defined(HIGS_LINKED_JEMALLOC)
  ASSERT_STREQ(allocator_name(), "jemalloc");
  if (std::getenv("MALLOC_CONF") == nullptr) {
    ssize_t decay = 0;
    size_t len = sizeof(decay);
    ASSERT_EQ(mallctl("opt.dirty_decay_ms", &decay, &len, nullptr, 0), 0);
    EXPECT_EQ(decay, -1);
    size_t oversize = 1;
    len = sizeof(oversize);
    ASSERT_EQ(mallctl("opt.oversize_threshold", &oversize, &len, nullptr, 0), 0);
    EXPECT_EQ(oversize, 0u);
  }
#else
  EXPECT_STREQ(allocator_name(), "system");
#endif
}

}  // namespace
}  // namespace higs
