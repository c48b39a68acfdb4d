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
// threshold) are still mapped per allocation. The project's executables
// therefore link jemalloc by default (CMake HIGS_ALLOCATOR), configured to
// keep freed extents of any size; the glibc settings then do nothing.
#pragma once

namespace higs {

// The allocator serving malloc in this process (linked or preloaded):
// "jemalloc", "tcmalloc" or "system".
const char* allocator_name();

// Applies the allocator settings above (idempotent). Returns false when the
// C library rejected them (non-glibc builds do nothing and return false).
bool configure_allocator();

// OpenMP wait policy. libgomp's default lets idle worker threads spin and
// call sched_yield between parallel regions; on a virtual machine each
// yield is a costly trap, and local SLAM runs thousands of small parallel
// regions per second. Measured on 12 frames of synth:1 with 2 threads:
// tracking 204 ms per frame with the active policy, 82 ms with the passive
// one (1 thread: 118 ms); keyframe mapping 279 ms vs 174 ms. libgomp reads
// the policy once, at load time, so when OMP_WAIT_POLICY is unset this sets
// it to PASSIVE and re-executes the program (/proc/self/exe) with the same
// arguments; a user's own OMP_WAIT_POLICY is left alone. Call first thing in
// main(); returns only when no re-execution happened (or it failed).
void use_passive_openmp_wait(char** argv);

// Sets torch's intra-op thread count: threads > 0 as given, 0 = all cores.
// Returns the count in effect.
int configure_threads(int threads);

}  // namespace higs
