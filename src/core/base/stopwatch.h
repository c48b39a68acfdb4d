// Wall-clock timing of phases (benchmarks, per-phase time breakdowns).
#pragma once
#include <chrono>

namespace higs {

using Clock = std::chrono::steady_clock;

// Seconds elapsed since t0.
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace higs
