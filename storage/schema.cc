// The archive schema and its migrations: see internal/schema.h. Every table is STRICT (a value
// of the wrong type is an error, not silently stored) and every foreign key is enforced
// (the connection sets PRAGMA foreign_keys = ON).
#include "storage/internal/schema.h"

#include <sqlite3.h>

#include <string>

#include "storage/internal/statement.h"

namespace mocapdb::storage::internal {
namespace {

// v1: the core tables.
Status ToV1(sqlite3* db, std::string_view place) {
  // meta: facts about the archive itself.
  //   key    'format' (always 'mocapdb-archive': how a foreign SQLite file is told apart),
  //          'created_by' (program and version), 'created_at' (ISO 8601 UTC)
  //   value  the text of that fact
  // skeletons: one row per distinct skeleton, shared by the motions that use it.
  //   hash           ContentHash of `definition`; equal skeletons give equal text (UNIQUE)
  //   joint_count    joints including End Sites
  //   channel_count  values per frame over all joints
  //   definition     canonical JSON: names, parents, offsets, channel layout, end_site
  // motions: one row per stored motion. AUTOINCREMENT: an id is never reused after a removal,
  // so ids held outside the archive (scripts, indexes) can never point at a different motion.
  //   name           display name (usually the file stem); not unique
  //   source         where it came from (a path); a new hash from the same source updates the row
  //   format         'bvh', 'asf/amc', 'c3d', ...
  //   content_hash   ContentHash of the source bytes (UNIQUE: the same bytes are stored once)
  //   frame_rate_hz  frames per second
  //   frame_count, joint_count, channel_count  the sizes of the frames blobs
  //   duration_s     frame_count / frame_rate_hz
  //   skeleton_id    the skeleton (never dangling: orphaned skeletons are deleted)
  //   imported_at    when the row was last written, ISO 8601 UTC ('2024-05-01T12:00:00Z')
  // frames: one row per motion, deleted with it.
  //   positions  float32 LE, frame_count x (3 * joint_count), world positions, file units
  //   channels   float32 LE, frame_count x channel_count, raw channel values (degrees)
  // labels: key/value metadata ('content' -> 'walk'), deleted with the motion.
  return Exec(db, R"sql(
    CREATE TABLE meta (
      key TEXT NOT NULL PRIMARY KEY,
      value TEXT NOT NULL
    ) STRICT;
    CREATE TABLE skeletons (
      id INTEGER PRIMARY KEY,
      hash TEXT NOT NULL UNIQUE,
      joint_count INTEGER NOT NULL,
      channel_count INTEGER NOT NULL,
      definition TEXT NOT NULL
    ) STRICT;
    CREATE TABLE motions (
      id INTEGER PRIMARY KEY AUTOINCREMENT,
      name TEXT NOT NULL,
      source TEXT NOT NULL,
      format TEXT NOT NULL,
      content_hash TEXT NOT NULL UNIQUE,
      frame_rate_hz REAL NOT NULL,
      frame_count INTEGER NOT NULL,
      joint_count INTEGER NOT NULL,
      channel_count INTEGER NOT NULL,
      duration_s REAL NOT NULL,
      skeleton_id INTEGER NOT NULL REFERENCES skeletons(id),
      imported_at TEXT NOT NULL
    ) STRICT;
    CREATE TABLE frames (
      motion_id INTEGER PRIMARY KEY REFERENCES motions(id) ON DELETE CASCADE,
      positions BLOB NOT NULL,
      channels BLOB NOT NULL
    ) STRICT;
    CREATE TABLE labels (
      motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
      key TEXT NOT NULL,
      value TEXT NOT NULL,
      PRIMARY KEY (motion_id, key)
    ) STRICT, WITHOUT ROWID;
    INSERT INTO meta (key, value) VALUES
      ('format', 'mocapdb-archive'),
      ('created_by', 'mocapdb 0.1.0'),
      ('created_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'));
  )sql",
              place);
}

// v2: indexes for the lookups the archive makes: labels by (key, value) for filters, motions by
// source (Put's update check), by name (Resolve) and by skeleton (orphan cleanup).
Status ToV2(sqlite3* db, std::string_view place) {
  return Exec(db, R"sql(
    CREATE INDEX labels_by_key_value ON labels (key, value);
    CREATE INDEX motions_by_source ON motions (source);
    CREATE INDEX motions_by_name ON motions (name);
    CREATE INDEX motions_by_skeleton ON motions (skeleton_id);
  )sql",
              place);
}

// v3: stored preparation and the persisted coarse index (issue 4).
// configurations: one row per search configuration ever used.
//   key         canonical text of the preparation and summary options (the sql/ layer's
//               ConfigurationKey); UNIQUE, so setting a configuration used before reuses its id
//   created_at  ISO 8601 UTC
// meta 'current_configuration' -> the id of the archive's current configuration.
// prepared: a motion's derived data for one configuration, deleted with the motion or the
// configuration. Rows of a configuration that is not current are stale: kept, never used.
//   summary     float32 LE, the fixed-length summary vector the coarse index holds. It comes
//               before `sequences` on purpose: SQLite stores columns in order, and a summary
//               behind a ~90 KB blob means reading its whole overflow chain. Measured at 10,000
//               motions: opening a search session read summaries in 1.6 s that way (3,000 rows
//               in the sqlite3 shell: 0.9 s behind the blob, 0.023 s in front of it).
//   sequences   engine::EncodePrepared bytes (A-LTK features, then the poses of every frame: an
//               A-LTK rerank reads a prefix, Archive::LoadSequencePrefixes)
// coarse_index: the serialised FLANN index of one configuration.
//   fingerprint  CoarseIndex::FingerprintOf the (motion id, summary) pairs it was built over,
//                16 lower-case hex digits: compared with the stored summaries on open
//   points       number of indexed motions
//   data         CoarseIndex::Serialize bytes (versioned, checksummed)
Status ToV3(sqlite3* db, std::string_view place) {
  return Exec(db, R"sql(
    CREATE TABLE configurations (
      id INTEGER PRIMARY KEY AUTOINCREMENT,
      key TEXT NOT NULL UNIQUE,
      created_at TEXT NOT NULL
    ) STRICT;
    CREATE TABLE prepared (
      id INTEGER PRIMARY KEY,
      motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
      configuration_id INTEGER NOT NULL REFERENCES configurations(id) ON DELETE CASCADE,
      summary BLOB NOT NULL,
      sequences BLOB NOT NULL,
      UNIQUE (configuration_id, motion_id)
    ) STRICT;
    CREATE INDEX prepared_by_motion ON prepared (motion_id);
    CREATE TABLE coarse_index (
      configuration_id INTEGER PRIMARY KEY REFERENCES configurations(id) ON DELETE CASCADE,
      fingerprint TEXT NOT NULL,
      points INTEGER NOT NULL,
      data BLOB NOT NULL,
      saved_at TEXT NOT NULL
    ) STRICT;
  )sql",
              place);
}

// window_index: the serialised window index of one configuration (engine/window_index.h), the
// coarse filter of partial queries; built on the first partial query that needs it. One row per
// part, so that a query reads only the part it searches:
//   part         0: the header (options, PCA, motion table); 1 + s: the windows of scale s
//   fingerprint  WindowIndex::FingerprintOf the (motion id, summary hash) pairs it holds, the
//                same in every part of one save (a part with another is stale)
//   points       windows (part 0: over every scale)
//   data         the part's bytes (versioned, checksummed)
// Additive: an archive of v3 lacks only this table, so readers of v3 stay allowed
// (kOldestReadableSchemaVersion) and see "no stored window index".
Status ToV4(sqlite3* db, std::string_view place) {
  return Exec(db, R"sql(
    CREATE TABLE window_index (
      configuration_id INTEGER NOT NULL REFERENCES configurations(id) ON DELETE CASCADE,
      part INTEGER NOT NULL,
      fingerprint TEXT NOT NULL,
      points INTEGER NOT NULL,
      data BLOB NOT NULL,
      saved_at TEXT NOT NULL,
      PRIMARY KEY (configuration_id, part)
    ) STRICT;
  )sql",
              place);
}

// v5: suggested labels (issue 21), apart from the given ones in `labels` so that every reader
// and filter of `labels` keeps meaning "given". One suggestion per (motion, key); a key with a
// given label has none (Archive::PutSuggestedLabels skips it, SetLabel removes it).
//   value         the suggested value
//   confidence    in [0, 1] (CHECK): the share of the neighbours' vote (search/label_vote.h)
//   method        how it was made ("knn altk k=10 configuration 2")
//   suggested_at  ISO 8601 UTC
// Additive like v4: readers of v3 and v4 archives see no suggestions.
Status ToV5(sqlite3* db, std::string_view place) {
  return Exec(db, R"sql(
    CREATE TABLE suggested_labels (
      motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
      key TEXT NOT NULL,
      value TEXT NOT NULL,
      confidence REAL NOT NULL CHECK (confidence >= 0 AND confidence <= 1),
      method TEXT NOT NULL,
      suggested_at TEXT NOT NULL,
      PRIMARY KEY (motion_id, key)
    ) STRICT, WITHOUT ROWID;
    CREATE INDEX suggested_labels_by_key_value ON suggested_labels (key, value);
  )sql",
              place);
}

struct Migration {
  int to_version;       // the user_version after this step
  const char* summary;  // for error messages
  Status (*apply)(sqlite3* db, std::string_view place);
};

// The ordered history. Append only.
constexpr Migration kMigrations[] = {
    {1, "core tables", ToV1},
    {2, "lookup indexes", ToV2},
    {3, "stored preparation and coarse index", ToV3},
    {4, "window index", ToV4},
    {5, "suggested labels", ToV5},
};
static_assert(std::size(kMigrations) == kCurrentSchemaVersion);

}  // namespace

Result<int> ReadSchemaVersion(sqlite3* db, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(Statement stmt, Statement::Prepare(db, "PRAGMA user_version", place));
  MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
  if (!row) return Status::Internal(place, "PRAGMA user_version returned no row");
  return static_cast<int>(stmt.ColumnInt64(0));
}

Status MigrateToCurrent(sqlite3* db, std::string_view place) {
  for (const Migration& step : kMigrations) {
    MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                             Transaction::Begin(db, Transaction::Kind::kWrite, place));
    // Read inside the write lock: another process may have applied this step meanwhile.
    MOCAPDB_ASSIGN_OR_RETURN(const int version, ReadSchemaVersion(db, place));
    if (version >= step.to_version) continue;  // the destructor ends the empty transaction
    const std::string context = std::string(place) + ": migration to schema v" +
                                std::to_string(step.to_version) + " (" + step.summary + ")";
    MOCAPDB_RETURN_IF_ERROR(step.apply(db, context));
    MOCAPDB_RETURN_IF_ERROR(
        Exec(db, "PRAGMA user_version = " + std::to_string(step.to_version), context));
    MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  }
  return Status::Ok();
}

}  // namespace mocapdb::storage::internal
