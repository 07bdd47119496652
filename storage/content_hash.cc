// XXH3-128 content hashes as hex text: see content_hash.h.
#include "storage/content_hash.h"

#include <xxhash.h>

namespace mocapdb {

std::string ContentHash(std::string_view bytes) {
  constexpr char kHexDigits[] = "0123456789abcdef";
  XXH128_canonical_t canonical;
  XXH128_canonicalFromHash(&canonical, XXH3_128bits(bytes.data(), bytes.size()));
  std::string hex;
  hex.reserve(2 * sizeof(canonical.digest));
  for (unsigned char byte : canonical.digest) {
    hex.push_back(kHexDigits[byte >> 4]);
    hex.push_back(kHexDigits[byte & 0x0f]);
  }
  return hex;
}

}  // namespace mocapdb
