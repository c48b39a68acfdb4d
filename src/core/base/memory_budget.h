// The process's memory budget: work whose size comes from user input (grid
// resolution, rays per step, frame count, array headers in files) estimates
// its memory before allocating and is refused with one line naming the
// setting and the estimate when the estimate exceeds the budget, instead of
// swapping the machine to a halt or dying in the allocator.
//
// Budget: set_memory_budget_bytes() (the executables' --memory-budget), else
// the environment variable HIGS_MEMORY_BUDGET_GB, else 75 % of physical memory.
#pragma once
#include <cstdint>
#include <string>

namespace higs {

// Installed RAM in bytes (0 when the system does not say).
int64_t physical_memory_bytes();

// bytes > 0 sets the budget; 0 restores the default.
void set_memory_budget_bytes(int64_t bytes);
int64_t memory_budget_bytes();

// "1.23 GiB", "45.6 MiB", "789 B".
std::string format_bytes(double bytes);

// Throws higs::Error "<what> needs about <bytes> (<how>), over the memory
// budget of <budget> (--memory-budget)" when bytes exceeds the budget.
// `what` names the key, file or frame count that sets the size.
void require_memory(double bytes, const std::string& what, const std::string& how = "");

}  // namespace higs
