// One 64-bit key per integer lattice cell (21 bits per axis, offset so that
// negative cells fit), for hashing cells of the grounding code's lattices.
#pragma once
#include <cstdint>

namespace higs {

inline int64_t lattice_cell_key(int64_t x, int64_t y, int64_t z) {
  constexpr int64_t kOff = 1 << 20, kMask = (1 << 21) - 1;
  return ((x + kOff) & kMask) << 42 | ((y + kOff) & kMask) << 21 | ((z + kOff) & kMask);
}

}  // namespace higs
