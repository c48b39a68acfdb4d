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

// Idle worker threads of OpenMP and OpenBLAS. libgomp's default lets idle
// worker threads spin and call sched_yield between parallel regions; on a
// virtual machine each yield is a costly trap, and local SLAM runs
// thousands of small parallel regions per second. Measured on 12 frames of
// synth:1 with 2 threads: tracking 204 ms per frame with the active policy,
// 82 ms with the passive one (1 thread: 118 ms); keyframe mapping 279 ms vs
// 174 ms. OpenBLAS's own (pthread) workers spin for 2^28 cycles after each
// product by default (OPENBLAS_THREAD_TIMEOUT = 28), competing with the
// OpenMP threads that run our kernels between two products: joint SDF + VL
// mapping of synth:0 took 3.83 s with the default, 3.35 s with 2^4 cycles
// (SDF-only mapping, which calls OpenBLAS little, 1.91 s either way). Both
// libraries read these settings once, at load time, so when
// OMP_WAIT_POLICY or OPENBLAS_THREAD_TIMEOUT is unset this sets it (PASSIVE,
// 4) and re-executes the program (/proc/self/exe) with the same arguments;
// a user's own values are left alone. Call first thing in main(); returns
// only when no re-execution happened (or it failed).
void use_passive_thread_waits(char** argv);

// Sets torch's intra-op thread count: threads > 0 as given, 0 = all cores.
// Returns the count in effect.
int configure_threads(int threads);

}  // namespace higs
