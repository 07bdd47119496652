// A word-at-a-time integrity checksum (not cryptographic) for the engine's binary formats: the
// serialised coarse index and the PCA model. It detects accidental corruption of a stored blob
// before a decoder trusts its sizes. Header-only; pure; thread-safe.
#ifndef MOCAPDB_ENGINE_INTERNAL_CHECKSUM_H_
#define MOCAPDB_ENGINE_INTERNAL_CHECKSUM_H_

#include <cstdint>
#include <cstring>
#include <string_view>

namespace mocapdb::engine::internal {

// A 64-bit finaliser that spreads every input bit over the output.
inline uint64_t Mix(uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

inline uint64_t Checksum(std::string_view bytes) {
  uint64_t h = 0x6d6f636170646231ULL ^ bytes.size();
  size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    h = (h ^ w) * 0x9e3779b97f4a7c15ULL;
    h ^= h >> 29;
  }
  uint64_t tail = 0;
  if (i < bytes.size()) std::memcpy(&tail, bytes.data() + i, bytes.size() - i);
  return Mix(h ^ tail);
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_CHECKSUM_H_
