// Byte helpers of the engine's index formats (coarse_index.cc, window_index.cc), which
// static_assert a little-endian host: a value appended or read as its own bytes. Header-only;
// pure; thread-safe.
#ifndef MOCAPDB_ENGINE_INTERNAL_LITTLE_ENDIAN_H_
#define MOCAPDB_ENGINE_INTERNAL_LITTLE_ENDIAN_H_

#include <cstring>
#include <string>

namespace mocapdb::engine::internal {

template <typename T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// REQUIRES: sizeof(T) readable bytes at p.
template <typename T>
T Get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_LITTLE_ENDIAN_H_
