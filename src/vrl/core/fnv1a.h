#pragma once
// FNV-1a, 64 bits: the checksum of vrl's files (model, record) and the hash of a run's config.

#include <cstddef>
#include <cstdint>

namespace vrl::core {

inline constexpr std::uint64_t kFnv1aOffset = 1469598103934665603ULL;

/// The hash of n bytes, continuing from `h` (pass an earlier result to hash pieces in turn).
inline std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h = kFnv1aOffset) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace vrl::core
