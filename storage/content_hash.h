// File: storage/content_hash.h
//
// The content hash that identifies a motion's source bytes in an archive: two imports of the same
// file bytes get the same hash, so the second is skipped (Archive::Put). XXH3-128 (xxHash 0.8),
// chosen for speed (several GB/s) with a collision chance far below any archive's size; it is not
// a cryptographic hash and must not be used against adversaries. Stateless, thread-safe.
#ifndef MOCAPDB_STORAGE_CONTENT_HASH_H_
#define MOCAPDB_STORAGE_CONTENT_HASH_H_

#include <string>
#include <string_view>

namespace mocapdb {

// Returns the XXH3-128 hash (seed 0) of `bytes` as 32 lowercase hex characters, in xxHash's
// canonical (big-endian) byte order, so the text is the same on every machine and run and equals
// what `xxhsum -H2` prints. Empty input is valid: "99aa06d3014798d86001c324468d497f".
// Cost: O(n), a few GB/s. Thread-safe.
std::string ContentHash(std::string_view bytes);

}  // namespace mocapdb

#endif  // MOCAPDB_STORAGE_CONTENT_HASH_H_
