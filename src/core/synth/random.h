// Seeded random numbers for the synthetic world that give the same values on
// every machine: std::mt19937_64's output sequence is fixed by the C++
// standard, but std::uniform_real_distribution / std::normal_distribution are
// implementation-defined, so the transforms below are our own.
#pragma once
#include <cmath>
#include <cstdint>
#include <random>

#include "core/base/stable_random.h"

namespace higs::synth {

// SplitMix64 (core/base/stable_random.h) also derives independent seeds and
// counter-based per-pixel random values here.
using higs::splitmix64;
using higs::unit_double;

// Seed of a sub-stream `stream` of `seed` (e.g. frame index, object index).
inline uint64_t derive_seed(uint64_t seed, uint64_t stream) {
  return splitmix64(seed ^ splitmix64(stream + 0x632BE59BD9B4E019ull));
}


class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}

  uint64_t next_u64() { return engine_(); }
  // [0,1)
  double uniform() { return unit_double(engine_()); }
  // [lo,hi)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Integer in [lo,hi] (inclusive).
  int64_t uniform_int(int64_t lo, int64_t hi) {
    const auto n = static_cast<uint64_t>(hi - lo + 1);
    return lo + static_cast<int64_t>(engine_() % n);  // bias < n / 2^64, irrelevant here
  }
  bool bernoulli(double p) { return uniform() < p; }
  // Standard normal by the Box-Muller transform (one value per call).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0,1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace higs::synth
