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


// The synthetic world's sampler: StableRng's engine and uniform draws, plus
// integer and Bernoulli draws and a Box-Muller normal that spends one pair of
// uniforms per value (StableRng keeps the second value; this one does not,
// which fixes every generated scene bit for bit, so it stays).
class Rng : public StableRng {
 public:
  using StableRng::StableRng;

  // Integer in [lo,hi] (inclusive).
  int64_t uniform_int(int64_t lo, int64_t hi) {
    const auto n = static_cast<uint64_t>(hi - lo + 1);
    return lo + static_cast<int64_t>(next_u64() % n);  // bias < n / 2^64, irrelevant here
  }
  bool bernoulli(double p) { return uniform() < p; }
  // Standard normal, one value per pair of uniforms.
  double normal() {
    const double u1 = 1.0 - uniform();  // (0,1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
};

}  // namespace higs::synth
