// File: fuzz/mutations.h
//
// Seeded mutations of real motion files, as a damaged disk or a buggy exporter leaves them
// (issue 24): for C3D, a header word, bytes of the parameter section, a marker label's bytes,
// or a truncation; for text formats (BVH, TRC, AMC), a number replaced by a hostile one, a byte
// made non-UTF-8 or a control character, a line dropped, or a truncation. Used by the fuzz
// targets' replay driver (fuzz/replay_main.cc: mutants of each corpus file in CI) and by the
// batch-import tests (tests/search/import_batch_test.cc). Header-only; deterministic: the same
// (bytes, seed) gives the same mutant on every machine (std::mt19937_64's output is specified;
// no std distribution is used). Stateless, thread-safe.
#ifndef MOCAPDB_FUZZ_MUTATIONS_H_
#define MOCAPDB_FUZZ_MUTATIONS_H_

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <random>
#include <string>
#include <string_view>

namespace mocapdb::fuzz {

namespace internal {

inline size_t Below(std::mt19937_64& rng, size_t n) { return n == 0 ? 0 : rng() % n; }

inline void Truncate(std::string* bytes, std::mt19937_64& rng, std::string* what) {
  const size_t keep = Below(rng, bytes->size());
  bytes->resize(keep);
  *what = "truncated to " + std::to_string(keep) + " bytes";
}

inline bool LooksLikeC3d(std::string_view bytes) {
  return bytes.size() >= 512 && static_cast<unsigned char>(bytes[1]) == 0x50;
}

inline std::string MutateC3d(std::string bytes, std::mt19937_64& rng, std::string* what) {
  const size_t parameter_start =
      static_cast<size_t>(std::max(1, static_cast<int>(static_cast<unsigned char>(bytes[0]))) - 1) *
      512;
  const size_t parameter_end = std::min(bytes.size(), parameter_start + 8 * 512);
  switch (Below(rng, 4)) {
    case 0: {  // a header word (words 2..256)
      const size_t word = 1 + Below(rng, 255);
      bytes[2 * word] = static_cast<char>(rng());
      bytes[2 * word + 1] = static_cast<char>(rng());
      *what = "header word " + std::to_string(word + 1);
      break;
    }
    case 1: {  // parameter bytes
      if (parameter_start + 4 >= parameter_end) return bytes.substr(0, bytes.size() / 2);
      const size_t n = 1 + Below(rng, 8);
      for (size_t k = 0; k < n; ++k) {
        bytes[parameter_start + 4 + Below(rng, parameter_end - parameter_start - 4)] =
            static_cast<char>(rng());
      }
      *what = std::to_string(n) + " parameter bytes";
      break;
    }
    case 2: {  // a marker label: non-UTF-8 bytes and control characters in POINT:LABELS
      const size_t at = bytes.find("LABELS", parameter_start);
      if (at == std::string::npos || at + 16 >= bytes.size()) return bytes.substr(0, 600);
      static constexpr std::array<unsigned char, 6> kBad = {0x00, 0x1B, 0x80, 0xC3, 0xE9, 0xFF};
      const size_t n = 1 + Below(rng, 4);
      for (size_t k = 0; k < n; ++k) {
        const size_t i = at + 10 + Below(rng, std::min<size_t>(64, bytes.size() - at - 10));
        bytes[i] = static_cast<char>(kBad[Below(rng, kBad.size())]);
      }
      *what = std::to_string(n) + " label bytes";
      break;
    }
    default:
      Truncate(&bytes, rng, what);
      break;
  }
  return bytes;
}

inline std::string MutateText(std::string bytes, std::mt19937_64& rng, std::string* what) {
  if (bytes.empty()) return bytes;
  switch (Below(rng, 4)) {
    case 0: {  // a number replaced by a hostile one
      static constexpr std::array<std::string_view, 8> kHostile = {
          "nan", "inf", "-1e39", "", "x", "99999999999", "-0", "1e-45"};
      size_t at = Below(rng, bytes.size());
      while (at < bytes.size() && !(bytes[at] >= '0' && bytes[at] <= '9')) ++at;
      if (at >= bytes.size()) return bytes.substr(0, bytes.size() / 2);
      size_t end = at;
      while (end < bytes.size() && (std::isdigit(static_cast<unsigned char>(bytes[end])) ||
                                    bytes[end] == '.' || bytes[end] == '-')) {
        ++end;
      }
      const std::string_view by = kHostile[Below(rng, kHostile.size())];
      *what = "number at byte " + std::to_string(at) + " -> '" + std::string(by) + "'";
      bytes.replace(at, end - at, by);
      break;
    }
    case 1: {  // a byte made non-UTF-8 or a control character
      static constexpr std::array<unsigned char, 5> kBad = {0x00, 0x1B, 0x80, 0xE9, 0xFF};
      const size_t at = Below(rng, bytes.size());
      bytes[at] = static_cast<char>(kBad[Below(rng, kBad.size())]);
      *what = "byte " + std::to_string(at);
      break;
    }
    case 2: {  // a line dropped
      const size_t at = bytes.rfind('\n', Below(rng, bytes.size()));
      const size_t from = at == std::string::npos ? 0 : at + 1;
      const size_t to = bytes.find('\n', from);
      bytes.erase(from, to == std::string::npos ? std::string::npos : to - from + 1);
      *what = "line at byte " + std::to_string(from) + " dropped";
      break;
    }
    default:
      Truncate(&bytes, rng, what);
      break;
  }
  return bytes;
}

}  // namespace internal

// Mutant `seed` of `bytes` (a C3D file when its second byte is 0x50 and it has a header, else
// text); `*what` says what was changed. An empty input gives an empty mutant.
inline std::string Mutate(std::string_view bytes, uint64_t seed, std::string* what) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + bytes.size());
  std::string copy(bytes);
  if (copy.empty()) return copy;
  return internal::LooksLikeC3d(copy) ? internal::MutateC3d(std::move(copy), rng, what)
                                      : internal::MutateText(std::move(copy), rng, what);
}

}  // namespace mocapdb::fuzz

#endif  // MOCAPDB_FUZZ_MUTATIONS_H_
