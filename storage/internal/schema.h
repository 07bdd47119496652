// File: storage/internal/schema.h
//
// Private to storage/: the archive's schema history. The schema version is PRAGMA user_version;
// a fresh database is version 0 and reaches the current version by running every migration
// step in order, each in its own write transaction, so creating an archive and upgrading an old
// one are the same code path. To change the schema: write one function `Status ToV3(sqlite3*)`
// in schema.cc, append {3, "summary", ToV3} to the list, and raise kCurrentSchemaVersion; never
// edit a published step (archives in the field were made by it).
//
// The tables (column documentation in schema.cc, next to the DDL):
//   meta       key/value facts: format = "mocapdb-archive" (how an archive is recognised),
//              created_by, created_at
//   skeletons  deduplicated skeletons: hash of the canonical JSON definition, the definition
//   motions    one row per motion: name, source, format, content_hash (UNIQUE), frame rate,
//              counts, duration, skeleton_id, imported_at
//   frames     one row per motion: positions and channels as float32 little-endian blobs
//   labels     (motion_id, key) -> value
//   configurations  search configurations (canonical key text); meta.current_configuration
//   prepared   (configuration_id, motion_id) -> prepared sequences blob, summary vector blob
//   coarse_index  configuration_id -> serialised FLANN index, fingerprint, point count
//   window_index  configuration_id -> serialised window index of partial queries (v4)
//   suggested_labels  (motion_id, key) -> suggested value, confidence, method, time (v5)
#ifndef MOCAPDB_STORAGE_INTERNAL_SCHEMA_H_
#define MOCAPDB_STORAGE_INTERNAL_SCHEMA_H_

#include <string_view>

#include "model/status.h"

struct sqlite3;

namespace mocapdb::storage::internal {

// The version this program writes; archives with a higher user_version are refused.
inline constexpr int kCurrentSchemaVersion = 5;
// The oldest version a read-only connection may use as it is: the steps after it only add
// tables whose absence readers handle (v4: window_index, read as "no stored window index";
// v5: suggested_labels, read as no suggestions).
inline constexpr int kOldestReadableSchemaVersion = 3;
// The value of meta.format in every archive.
inline constexpr std::string_view kArchiveFormatName = "mocapdb-archive";

// Reads PRAGMA user_version. Errors as SqliteStatus.
Result<int> ReadSchemaVersion(sqlite3* db, std::string_view place);

// Brings the database from its current user_version to kCurrentSchemaVersion, one step per
// transaction (BEGIN IMMEDIATE: concurrent openers serialise, and a step another process already
// applied is skipped). A failed step rolls back and leaves the archive at the previous version.
// REQUIRES: a writable connection, not inside a transaction, version <= kCurrentSchemaVersion.
Status MigrateToCurrent(sqlite3* db, std::string_view place);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_SCHEMA_H_
