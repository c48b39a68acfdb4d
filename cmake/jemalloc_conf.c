/* jemalloc options of the project's executables (see HIGS_ALLOCATOR in
 * cmake/HigsTarget.cmake). jemalloc reads this weak symbol at start-up; the
 * MALLOC_CONF environment variable, when set, is applied after it.
 * - oversize_threshold:0 serves large blocks from the normal arenas instead
 *   of a dedicated one that returns them to the system at once;
 * - dirty_decay_ms / muzzy_decay_ms -1: freed pages stay with the process
 *   for reuse. Tensor buffers of the same sizes are freed and re-allocated
 *   every optimisation step or query batch, and a page returned to the
 *   system costs a fault and a zeroing when it comes back. The price is
 *   that resident memory stays at its peak, as with glibc's heap. */
const char* malloc_conf = "oversize_threshold:0,dirty_decay_ms:-1,muzzy_decay_ms:-1";
