#include "core/base/memory_budget.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

#include "core/base/error.h"

namespace higs {
namespace {

std::atomic<int64_t> g_budget_bytes{0};  // 0 = default

constexpr double kDefaultFraction = 0.75;
constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;

int64_t default_budget() {
  if (const char* env = std::getenv("HIGS_MEMORY_BUDGET_GB")) {
    char* end = nullptr;
    const double gb = std::strtod(env, &end);
    if (end != env && *end == '\0' && gb > 0) return static_cast<int64_t>(gb * kGiB);
  }
  const int64_t phys = physical_memory_bytes();
  return phys > 0 ? static_cast<int64_t>(kDefaultFraction * double(phys)) : int64_t(8) * 1024 * 1024 * 1024;
}

}  // namespace

int64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? int64_t(pages) * int64_t(page) : 0;
}

void set_memory_budget_bytes(int64_t bytes) { g_budget_bytes = bytes > 0 ? bytes : 0; }

int64_t memory_budget_bytes() {
  const int64_t b = g_budget_bytes.load();
  return b > 0 ? b : default_budget();
}

std::string format_bytes(double bytes) {
  char buf[48];
  if (bytes >= kGiB) {
    std::snprintf(buf, sizeof(buf), "%.2f GiB", bytes / kGiB);
  } else if (bytes >= 1024.0 * 1024.0) {
    std::snprintf(buf, sizeof(buf), "%.1f MiB", bytes / (1024.0 * 1024.0));
  } else {
    std::snprintf(buf, sizeof(buf), "%.0f B", bytes);
  }
  return buf;
}

void require_memory(double bytes, const std::string& what, const std::string& how) {
  const double budget = double(memory_budget_bytes());
  if (!(bytes <= budget)) {  // also refuses NaN estimates
    throw Error(what + " needs about " + format_bytes(bytes) + (how.empty() ? "" : " (" + how + ")") +
                ", over the memory budget of " + format_bytes(budget) +
                " (--memory-budget GB or HIGS_MEMORY_BUDGET_GB raises it)");
  }
}

}  // namespace higs
