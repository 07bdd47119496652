// libFuzzer target: engine/prepared_codec.h DecodePrepared on arbitrary bytes (what a damaged
// or hostile archive's `prepared.sequences` blob can hold). Any input must decode or give
// Corruption, never crash or allocate beyond the blob's size; a blob that decodes must encode
// back to exactly the same bytes in its version's layout (one encoding per value), and its
// features decoded alone from the prefix PreparedPrefixBytes names are the same. Seeds:
// fuzz/corpus/prepared_codec (small hand-built blobs).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "engine/prepared_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  mocapdb::Result<mocapdb::engine::Prepared> decoded = mocapdb::engine::DecodePrepared(bytes);
  if (!decoded.ok()) {
    if (!decoded.status().IsCorruption()) std::abort();
    return 0;
  }
  // A blob that decodes has a version (1 or 2) at offset 4; it encodes back in that layout.
  std::uint32_t version = 0;
  for (int i = 0; i < 4; ++i) version |= std::uint32_t{data[4 + i]} << (8 * i);
  if (mocapdb::engine::EncodePrepared(*decoded, version) != bytes) std::abort();
  // The features alone, from the prefix PreparedPrefixBytes names, are the same features.
  using mocapdb::engine::PreparedParts;
  const size_t prefix = mocapdb::engine::PreparedPrefixBytes(
      bytes.substr(0, mocapdb::engine::kPreparedHeadBytes), size, PreparedParts::kFeatures);
  mocapdb::Result<mocapdb::engine::Prepared> features =
      mocapdb::engine::DecodePrepared(bytes.substr(0, prefix), PreparedParts::kFeatures);
  if (!features.ok() || features->features.features != decoded->features.features ||
      features->features.frames != decoded->features.frames ||
      features->joints != decoded->joints) {
    std::abort();
  }
  return 0;
}
