// armenv's one FNV-1a (64-bit): the server's request digests and spec hash, the model hash.
#pragma once

#include <cstdint>
#include <string>

namespace armenv {

inline constexpr uint64_t kFnv1aOffset = 14695981039346656037ull;

// (bytes, seed = the FNV offset basis) => 64-bit FNV-1a digest; a digest passed as the seed
// continues it over more bytes
inline uint64_t Fnv1a64(const uint8_t* data, int64_t size, uint64_t seed = kFnv1aOffset) {
  uint64_t h = seed;
  for (int64_t i = 0; i < size; ++i) {
    h ^= data[i];
    h *= 1099511628211ull;
  }
  return h;
}
inline uint64_t Fnv1a64(const std::string& bytes, uint64_t seed = kFnv1aOffset) {
  return Fnv1a64(reinterpret_cast<const uint8_t*>(bytes.data()), static_cast<int64_t>(bytes.size()),
                 seed);
}

}  // namespace armenv
