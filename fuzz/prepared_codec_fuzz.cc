// libFuzzer target: engine/prepared_codec.h DecodePrepared on arbitrary bytes (what a damaged
// or hostile archive's `prepared.sequences` blob can hold). Any input must decode or give
// Corruption, never crash or allocate beyond the blob's size; a blob that decodes must encode
// back to exactly the same bytes (the format has one encoding per value). Seeds:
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
  if (mocapdb::engine::EncodePrepared(*decoded) != bytes) std::abort();
  return 0;
}
