#include "core/base/runtime.h"

#include <ATen/Parallel.h>

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <thread>
#include <utility>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace higs {

const char* allocator_name() {
  // Symbols only these allocators export; the C library has neither.
  if (dlsym(RTLD_DEFAULT, "mallctl") != nullptr) return "jemalloc";
  if (dlsym(RTLD_DEFAULT, "tc_version") != nullptr) return "tcmalloc";
  return "system";
}

bool configure_allocator() {
#if defined(__GLIBC__)
  static const bool ok = [] {
    constexpr int kMmapThreshold = 32 << 20;  // glibc's maximum on 64-bit
    constexpr int kTrimThreshold = 1 << 30;   // keep up to 1 GiB of freed heap
    constexpr int kTopPad = 64 << 20;         // grow the heap in 64 MiB steps
    return mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1 &&
           mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1 && mallopt(M_TOP_PAD, kTopPad) == 1;
  }();
  return ok;
#else
  return false;
#endif
}

void use_passive_thread_waits(char** argv) {
  if (argv == nullptr) return;
  bool changed = false;
  for (const auto& [name, value] : {std::pair<const char*, const char*>{"OMP_WAIT_POLICY", "PASSIVE"},
                                    {"OPENBLAS_THREAD_TIMEOUT", "4"}}) {
    if (std::getenv(name) == nullptr) {
      ::setenv(name, value, 1);
      changed = true;
    }
  }
  if (changed) ::execv("/proc/self/exe", argv);
  // execv failed (no /proc): carry on with the libraries' defaults.
}

int configure_threads(int threads) {
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  at::set_num_threads(threads > 0 ? threads : cores);
  return at::get_num_threads();
}

}  // namespace higs
