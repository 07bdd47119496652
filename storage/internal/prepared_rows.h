// File: storage/internal/prepared_rows.h
//
// Private to storage/: writing one stored-preparation row inside a transaction the caller holds,
// shared by Archive::Put (same transaction as the motion) and Archive::PutPreparations (many rows
// in one transaction). Summaries are float32 little-endian blobs. Not thread-safe.
#ifndef MOCAPDB_STORAGE_INTERNAL_PREPARED_ROWS_H_
#define MOCAPDB_STORAGE_INTERNAL_PREPARED_ROWS_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"
#include "storage/archive.h"

struct sqlite3;

namespace mocapdb::storage::internal {

// Inserts or replaces the (configuration, motion) row. InvalidArgument "<place>: preparation:
// no configuration 7" / "...: no motion 9" / "...: empty summary". REQUIRES: an open write
// transaction (the caller's rollback undoes a failure).
Status WritePreparation(sqlite3* db, const StoredPreparation& row, std::string_view place);

// float32 little-endian bytes of `values`, and back (Corruption naming `place` when the size is
// not a multiple of 4).
std::string EncodeFloats(const std::vector<float>& values);
Result<std::vector<float>> DecodeFloats(std::string_view bytes, std::string_view place);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_PREPARED_ROWS_H_
