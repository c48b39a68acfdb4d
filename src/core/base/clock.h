// Time: wall-clock timing of phases (benchmarks, per-phase time breakdowns)
// and the UTC stamps written into map files and weight sidecars.
#pragma once
#include <chrono>
#include <string>

namespace higs {

using Clock = std::chrono::steady_clock;

// Seconds elapsed since t0.
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The current time as ISO 8601 UTC, "2026-12-15T14:58:12Z" (thread-safe).
std::string utc_now();

}  // namespace higs
