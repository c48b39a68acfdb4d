// Process-wide settings for tensor work, applied once at start-up by every
// executable (CLI, benchmarks, tests).
//
// Memory allocator: glibc serves blocks above M_MMAP_THRESHOLD with fresh
// mmap() pages and trims the heap top above M_TRIM_THRESHOLD, so every
// optimisation step that frees and re-allocates its activation tensors pays
// page faults and page zeroing again. Measured on the MLP and grid mapping
// tests, that kernel work took two thirds of the run time (sys time about
// equal to user time). Raising both thresholds keeps freed tensor buffers in
// the heap for reuse; blocks above 32 MiB (glibc's ceiling for the
// threshold) are still mapped per allocation.
#pragma once

namespace higs {

// Applies the allocator settings above (idempotent). Returns false when the
// C library rejected them (non-glibc builds do nothing and return false).
bool configure_allocator();

// Sets torch's intra-op thread count: threads > 0 as given, 0 = all cores.
// Returns the count in effect.
int configure_threads(int threads);

}  // namespace higs
