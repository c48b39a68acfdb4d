// FNV-1a 64-bit hashing (Fowler, Noll, Vo), the content hash behind map
// checksums, decoder hashes and weights-file hashes: "fnv1a64:<16 hex>".
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace higs {

constexpr uint64_t kFnv1a64Seed = 1469598103934665603ull;

inline void fnv1a64_update(uint64_t& h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
}

// "fnv1a64:" and the hash as 16 hex digits.
inline std::string fnv1a64_text(uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return std::string("fnv1a64:") + buf;
}

}  // namespace higs
