// The archive in PostgreSQL: see internal/postgres_backend.h. Statement by statement the same
// steps as the SQLite backend (sqlite_backend.cc), with the server's constraints and locks where
// SQLite relies on its single writer.
#include "storage/internal/postgres_backend.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <unordered_map>
#include <utility>

#include "storage/content_hash.h"
#include "storage/internal/codec.h"
#include "storage/internal/motion_filter.h"
#include "storage/internal/postgres_schema.h"
#include "storage/internal/prepared_rows.h"
#include "storage/internal/schema.h"
#include "storage/postgres_queries.h"

namespace mocapdb::storage::internal {
namespace {

constexpr std::string_view kNowUtc =
    "to_char(now() AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"')";
constexpr std::string_view kCurrentKey = "current_configuration";
constexpr std::string_view kUniqueViolation = "23505";

Status MotionNotFound(std::string_view place, int64_t id) {
  return Status::NotFound(place, "no motion " + std::to_string(id));
}

MotionInfo InfoOf(const PgResult& r, int row) {
  MotionInfo info;
  info.id = r.Int64(row, 0);
  info.name = r.Text(row, 1);
  info.source = r.Text(row, 2);
  info.format = r.Text(row, 3);
  info.content_hash = r.Text(row, 4);
  info.frame_rate_hz = r.Double(row, 5);
  info.frame_count = static_cast<int>(r.Int64(row, 6));
  info.joint_count = static_cast<int>(r.Int64(row, 7));
  info.duration_s = r.Double(row, 8);
  info.skeleton_id = r.Int64(row, 9);
  info.imported_at = r.Text(row, 10);
  return info;
}

std::string HexFingerprint(uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016" PRIx64, value);
  return text;
}

// InvalidArgument "<place>: no <what> <id>" unless mocapdb.<table> holds row `id`: the check a
// write makes before it refers to a row, for the message the foreign key would not give.
Status RequireRow(const PgConnection& conn, std::string_view table, std::string_view what,
                  int64_t id, std::string_view place) {
  PgParams key;
  key.Int64(id);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult found,
      conn.Exec("SELECT 1 FROM mocapdb." + std::string(table) + " WHERE id = $1", key, place));
  if (found.rows() == 0) {
    return Status::InvalidArgument(place, "no " + std::string(what) + " " + std::to_string(id));
  }
  return Status::Ok();
}

bool IsBlank(std::string_view text) {
  return text.find_first_not_of(" \t\r\n") == std::string_view::npos;
}

}  // namespace

PostgresBackend::PostgresBackend(PgConnection conn, std::string display, bool read_only,
                                 int schema_version)
    : conn_(std::move(conn)),
      place_(std::move(display)),
      read_only_(read_only),
      schema_version_(schema_version) {}

PostgresBackend::~PostgresBackend() = default;

Status PostgresBackend::CheckWritable() const {
  if (!reader_role_.empty()) {
    return Status::NotSupported(place_, "role " + reader_role_ +
                                            " may only read this archive (permission denied for "
                                            "table motions; a writer role may import and remove)");
  }
  if (standby_) {
    return Status::NotSupported(place_,
                                "the server is a hot standby (in recovery), which only reads: "
                                "write to the primary, or name both in a multi-host URI "
                                "(postgresql://primary,standby/db)");
  }
  if (read_only_) return Status::NotSupported(place_, "archive opened read-only");
  return ConnectPrimary();
}

Status PostgresBackend::CheckIndexWritable() const {
  Status writable = CheckWritable();
  // No primary to save it on: the index stays in memory, as on a read-only handle.
  if (writable.IsIOError()) {
    return Status::NotSupported(
        place_, "no primary to save the index on (" + std::string(writable.message()) + ")");
  }
  return writable;
}

Result<std::unique_ptr<Backend>> PostgresBackend::Open(std::string_view location,
                                                       const OpenOptions& options,
                                                       std::string* display) {
  // Replicas (internal/postgres_backend.h): a host list whose target_session_attrs does not
  // ask for the primary reads from a standby and writes to the primary, which a writable
  // handle connects to at its first write.
  MOCAPDB_ASSIGN_OR_RETURN(const PgHostList hosts, ParsePgHosts(location));
  const std::string& asked = hosts.target_session_attrs;
  const bool replicated = hosts.hosts > 1 && asked != "read-write" && asked != "primary";
  const std::string read_attrs = asked.empty() || asked == "any" ? "prefer-standby" : asked;
  MOCAPDB_ASSIGN_OR_RETURN(PgConnection conn,
                           PgConnection::Connect(location, display, replicated ? read_attrs : ""));
  std::string place = *display;
  // Session settings: a writer waits busy_timeout_ms for a lock (then Busy), and a read-only
  // session cannot write even by mistake.
  const std::string lock_timeout =
      "SET lock_timeout = " + std::to_string(std::max(0, options.busy_timeout_ms));
  MOCAPDB_RETURN_IF_ERROR(conn.Exec(lock_timeout, place).status());
  // A hot standby (in recovery) only reads. Named alone, a writable open of one gives a
  // read-only handle, as for a role that may only read, so that a query reads instead of
  // failing on its first index save; reached through a replicated location, the handle reads
  // there and writes to the primary.
  bool in_recovery = false;
  if (!options.read_only) {
    MOCAPDB_ASSIGN_OR_RETURN(const PgResult recovery,
                             conn.Exec("SELECT pg_is_in_recovery()", place));
    in_recovery = recovery.rows() == 1 && recovery.Int64(0, 0) != 0;
  }
  bool deferred = replicated && in_recovery;
  const bool standby = in_recovery && !deferred;
  const bool read_only = options.read_only || standby;
  MOCAPDB_ASSIGN_OR_RETURN(int version, ReadPostgresSchemaVersion(conn, place));
  std::unique_ptr<PgConnection> read;
  std::string read_place;
  if (deferred && version < kCurrentSchemaVersion && options.create_if_missing) {
    // Creating or migrating the schema is a write: on the primary, now.
    std::string primary_display;
    MOCAPDB_ASSIGN_OR_RETURN(PgConnection primary,
                             PgConnection::Connect(location, &primary_display, "read-write"));
    MOCAPDB_RETURN_IF_ERROR(primary.Exec(lock_timeout, primary_display).status());
    read = std::make_unique<PgConnection>(std::move(conn));
    read_place = std::move(place);
    conn = std::move(primary);
    place = primary_display;
    *display = primary_display;
    deferred = false;
    MOCAPDB_ASSIGN_OR_RETURN(version, ReadPostgresSchemaVersion(conn, place));
  }
  const std::string current = "v" + std::to_string(kCurrentSchemaVersion);
  if (version == 0) {
    if (!options.create_if_missing || read_only) {
      return Status::NotFound(
          place, std::string("no such archive (the database has no schema mocapdb; "
                             "import into it once to create the archive") +
                     (standby ? " on the primary: this server is a hot standby)" : ")"));
    }
  } else if (version > kCurrentSchemaVersion) {
    return Status::NotSupported(place, "archive schema v" + std::to_string(version) +
                                           " is newer than " + current +
                                           ", the newest this program knows: use a newer mocapdb");
  }
  if (!read_only && !deferred && version < kCurrentSchemaVersion) {
    MOCAPDB_RETURN_IF_ERROR(MigratePostgresToCurrent(conn, place));
    MOCAPDB_ASSIGN_OR_RETURN(version, ReadPostgresSchemaVersion(conn, place));
  }
  if (read != nullptr) {
    // The standby has not replayed the schema just made: read on the primary.
    MOCAPDB_ASSIGN_OR_RETURN(const int read_version, ReadPostgresSchemaVersion(*read, read_place));
    if (read_version != version) read.reset();
  }
  if (read_only) {
    MOCAPDB_RETURN_IF_ERROR(conn.Exec("SET default_transaction_read_only = on", place).status());
  }
  // A role that may only read (README "A team's archive on PostgreSQL") opens as a read-only
  // handle, so that a query's session reads as it does from a read-only file instead of
  // failing on the first index it would save.
  std::string reader;
  if (!read_only) {
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult may,
        conn.Exec("SELECT has_table_privilege('mocapdb.motions', 'INSERT'), current_user::text",
                  place));
    if (may.rows() == 1 && may.Int64(0, 0) == 0) reader = may.Text(0, 1);
  }
  auto backend = std::unique_ptr<PostgresBackend>(
      new PostgresBackend(std::move(conn), place, read_only || !reader.empty(), version));
  backend->reader_role_ = reader;
  backend->standby_ = standby;
  backend->read_ = std::move(read);
  backend->read_place_ = std::move(read_place);
  backend->deferred_ = deferred;
  if (deferred) {
    backend->location_ = std::string(location);
    backend->lock_timeout_ = lock_timeout;
  }
  return std::unique_ptr<Backend>(std::move(backend));
}

Status PostgresBackend::ConnectPrimary() const {
  if (!deferred_) return Status::Ok();
  std::string display;
  MOCAPDB_ASSIGN_OR_RETURN(PgConnection primary,
                           PgConnection::Connect(location_, &display, "read-write"));
  MOCAPDB_RETURN_IF_ERROR(primary.Exec(lock_timeout_, display).status());
  read_ = std::make_unique<PgConnection>(std::move(conn_));
  read_place_ = std::move(place_);
  conn_ = std::move(primary);
  place_ = std::move(display);
  deferred_ = false;
  return Status::Ok();
}

void* PostgresBackend::postgres_handle() const {
  // A writable handle's SQL is for the primary; a failed connect leaves the standby's (whose
  // server then refuses a write, naming itself).
  if (deferred_ && !read_only_) (void)ConnectPrimary();
  return conn_.get();
}

Result<PutResult> PostgresBackend::Put(const Motion& motion, std::string_view content_hash,
                                       const StoredPreparation* preparation) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  wrote_ = true;
  MOCAPDB_ASSIGN_OR_RETURN(const MotionBlobs blobs, ValidatedBlobs(motion, content_hash));
  const std::string place = place_ + ": put " + motion.name;
  const std::string skeleton_text = EncodeSkeleton(motion.skeleton);

  // What is stored under this hash: kSkipped with its note.
  auto skipped = [&]() -> Result<PutResult> {
    PgParams hash;
    hash.Text(content_hash);
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult same,
        conn_.Exec("SELECT id, name FROM mocapdb.motions WHERE content_hash = $1", hash, place));
    if (same.rows() == 0) return Status::Internal(place, "no motion under the conflicting hash");
    PutResult result;
    result.id = same.Int64(0, 0);
    result.kind = PutKind::kSkipped;
    result.note =
        "same content as motion " + std::to_string(result.id) + " (" + same.Text(0, 1) + ")";
    return result;
  };

  {
    MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                             PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place));
    PgParams hash;
    hash.Text(content_hash);
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult same,
        conn_.Exec("SELECT 1 FROM mocapdb.motions WHERE content_hash = $1", hash, place));
    if (same.rows() > 0) return skipped();  // nothing written; the guard rolls back

    int64_t id = 0;
    if (!motion.source.empty()) {
      PgParams source;
      source.Text(motion.source);
      MOCAPDB_ASSIGN_OR_RETURN(const PgResult by_source,
                               conn_.Exec("SELECT id, content_hash FROM mocapdb.motions WHERE "
                                          "source = $1 ORDER BY id LIMIT 1 FOR UPDATE",
                                          source, place));
      // Another client may have committed these very bytes from this source since the first
      // look: that is a skip, not an update.
      if (by_source.rows() > 0 && by_source.Text(0, 1) == content_hash) return skipped();
      if (by_source.rows() > 0) id = by_source.Int64(0, 0);
    }
    const bool update = id != 0;

    // DO UPDATE (not NOTHING) so that the row is returned and locked either way: a concurrent
    // Remove cannot delete it as an orphan before this motion is committed.
    PgParams skeleton;
    skeleton.Text(ContentHash(skeleton_text))
        .Int64(motion.skeleton.joint_count())
        .Int64(motion.skeleton.channel_count())
        .Text(skeleton_text);
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult skeleton_row,
        conn_.Exec("INSERT INTO mocapdb.skeletons (hash, joint_count, channel_count, definition) "
                   "VALUES ($1, $2, $3, $4) ON CONFLICT (hash) DO UPDATE SET hash = "
                   "excluded.hash RETURNING id, definition",
                   skeleton, place));
    if (skeleton_row.rows() != 1) return Status::Internal(place, "the skeleton was not written");
    if (skeleton_row.Text(0, 1) != skeleton_text) {
      return Status::Internal(place, "two different skeletons share a hash");
    }
    const int64_t skeleton_id = skeleton_row.Int64(0, 0);

    PgParams row;
    row.Text(motion.name)
        .Text(motion.source)
        .Text(motion.format)
        .Text(content_hash)
        .Double(motion.frame_rate_hz)
        .Int64(motion.frame_count)
        .Int64(motion.joint_count())
        .Int64(motion.skeleton.channel_count())
        .Double(motion.duration_s())
        .Int64(skeleton_id);
    if (update) row.Int64(id);
    const std::string sql =
        update ? "UPDATE mocapdb.motions SET name = $1, format = $3, content_hash = $4, "
                 "frame_rate_hz = $5, frame_count = $6, joint_count = $7, channel_count = $8, "
                 "duration_s = $9, skeleton_id = $10, imported_at = " +
                     std::string(kNowUtc) + " WHERE id = $11 AND source = $2 RETURNING id"
               : "INSERT INTO mocapdb.motions (name, source, format, content_hash, "
                 "frame_rate_hz, frame_count, joint_count, channel_count, duration_s, "
                 "skeleton_id, imported_at) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, " +
                     std::string(kNowUtc) + ") ON CONFLICT (content_hash) DO NOTHING RETURNING id";
    PgError error;
    Result<PgResult> written = conn_.Exec(sql, row, place, &error);
    const bool conflict = written.ok() ? written->rows() == 0 : error.sqlstate == kUniqueViolation;
    // On a conflict another client stored the same bytes after our first look and committed:
    // that motion stands, and this Put writes nothing (the guard rolls back at the block's end).
    if (!written.ok() && !conflict) return written.status();
    if (!conflict) {
      id = written->Int64(0, 0);
      PgParams frames;
      frames.Int64(id).Bytes(blobs.positions).Bytes(blobs.channels);
      MOCAPDB_RETURN_IF_ERROR(
          conn_
              .Exec("INSERT INTO mocapdb.frames (motion_id, positions, channels) VALUES ($1, $2, "
                    "$3) ON CONFLICT (motion_id) DO UPDATE SET positions = excluded.positions, "
                    "channels = excluded.channels",
                    frames, place)
              .status());
      PgParams motion_id;
      motion_id.Int64(id);
      if (update) {
        MOCAPDB_RETURN_IF_ERROR(
            conn_.Exec("DELETE FROM mocapdb.labels WHERE motion_id = $1", motion_id, place)
                .status());
        // Suggestions were made from the old frames too.
        MOCAPDB_RETURN_IF_ERROR(
            conn_
                .Exec("DELETE FROM mocapdb.suggested_labels WHERE motion_id = $1", motion_id, place)
                .status());
        // Derived rows were made from the old frames: none of them is valid any more.
        MOCAPDB_RETURN_IF_ERROR(
            conn_.Exec("DELETE FROM mocapdb.prepared WHERE motion_id = $1", motion_id, place)
                .status());
      }
      for (const auto& [key, value] : motion.labels) {
        PgParams label;
        label.Int64(id).Text(key).Text(value);
        MOCAPDB_RETURN_IF_ERROR(
            conn_
                .Exec("INSERT INTO mocapdb.labels (motion_id, key, value) VALUES ($1, $2, $3)",
                      label, place)
                .status());
      }
      if (preparation != nullptr) {
        StoredPreparation prepared = *preparation;
        prepared.motion_id = id;
        MOCAPDB_RETURN_IF_ERROR(WritePreparation(prepared, place));
      }
      if (update) {
        // Orphaned skeletons go in a savepoint: one a concurrent Put is about to use again
        // (its foreign key check fails the delete) simply stays for a later cleanup.
        MOCAPDB_RETURN_IF_ERROR(conn_.Exec("SAVEPOINT orphans", place).status());
        Result<PgResult> orphans = conn_.Exec(
            "DELETE FROM mocapdb.skeletons AS s WHERE NOT EXISTS (SELECT 1 FROM "
            "mocapdb.motions AS m WHERE m.skeleton_id = s.id)",
            place);
        MOCAPDB_RETURN_IF_ERROR(
            conn_
                .Exec(orphans.ok() ? "RELEASE SAVEPOINT orphans" : "ROLLBACK TO SAVEPOINT orphans",
                      place)
                .status());
      }
      MOCAPDB_RETURN_IF_ERROR(txn.Commit());
      PutResult result;
      result.id = id;
      result.kind = update ? PutKind::kUpdated : PutKind::kInserted;
      return result;
    }
  }
  return skipped();
}

Status PostgresBackend::WritePreparation(const StoredPreparation& row, std::string_view place) {
  const std::string where = std::string(place) + ": preparation";
  if (row.summary.empty()) return Status::InvalidArgument(where, "empty summary");
  MOCAPDB_RETURN_IF_ERROR(
      RequireRow(conn_, "configurations", "configuration", row.configuration_id, where));
  MOCAPDB_RETURN_IF_ERROR(RequireRow(conn_, "motions", "motion", row.motion_id, where));
  PgParams insert;
  insert.Int64(row.motion_id)
      .Int64(row.configuration_id)
      .Bytes(EncodeFloats(row.summary))
      .Bytes(row.sequences);
  return conn_
      .Exec(
          "INSERT INTO mocapdb.prepared (motion_id, configuration_id, summary, sequences) "
          "VALUES ($1, $2, $3, $4) ON CONFLICT (configuration_id, motion_id) DO UPDATE SET "
          "summary = excluded.summary, sequences = excluded.sequences",
          insert, where)
      .status();
}

namespace {

std::vector<Configuration> ConfigurationsOf(const PgResult& r, int64_t current_id) {
  std::vector<Configuration> out;
  for (int i = 0; i < r.rows(); ++i) {
    Configuration c;
    c.id = r.Int64(i, 0);
    c.key = r.Text(i, 1);
    c.created_at = r.Text(i, 2);
    c.prepared = r.Int64(i, 3);
    c.current = c.id == current_id;
    out.push_back(std::move(c));
  }
  return out;
}

Result<int64_t> ReadCurrentId(const PgConnection& conn, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r, conn.Exec(postgres::kCurrentConfigurationId, place));
  return r.rows() > 0 ? r.Int64(0, 0) : 0;
}

}  // namespace

Result<Configuration> PostgresBackend::SetCurrentConfiguration(std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  wrote_ = true;
  const std::string place = place_ + ": configuration";
  if (key.empty()) return Status::InvalidArgument(place, "empty configuration key");
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place));
  PgParams k;
  k.Text(key);
  MOCAPDB_RETURN_IF_ERROR(conn_
                              .Exec("INSERT INTO mocapdb.configurations (key, created_at) VALUES "
                                    "($1, " +
                                        std::string(kNowUtc) + ") ON CONFLICT (key) DO NOTHING",
                                    k, place)
                              .status());
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult row,
      conn_.Exec("SELECT id FROM mocapdb.configurations WHERE key = $1", k, place));
  if (row.rows() != 1) return Status::Internal(place, "configuration row vanished after insert");
  const int64_t id = row.Int64(0, 0);
  PgParams set;
  set.Text(kCurrentKey).Text(std::to_string(id));
  MOCAPDB_RETURN_IF_ERROR(conn_
                              .Exec("INSERT INTO mocapdb.meta (key, value) VALUES ($1, $2) ON "
                                    "CONFLICT (key) DO UPDATE SET value = excluded.value",
                                    set, place)
                              .status());
  PgParams by_id;
  by_id.Int64(id);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult rows,
      conn_.Exec(std::string(postgres::kConfigurationRows) + "WHERE c.id = $1::bigint", by_id,
                 place));
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  std::vector<Configuration> configs = ConfigurationsOf(rows, id);
  if (configs.size() != 1) return Status::Internal(place, "configuration row not found");
  return configs[0];
}

Result<Configuration> PostgresBackend::CurrentConfiguration() const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t current, ReadCurrentId(reader(), read_place()));
  if (current == 0) return Status::NotFound(read_place(), "no current configuration");
  PgParams by_id;
  by_id.Int64(current);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult rows,
      reader().Exec(std::string(postgres::kConfigurationRows) + "WHERE c.id = $1::bigint", by_id,
                    read_place()));
  std::vector<Configuration> configs = ConfigurationsOf(rows, current);
  if (configs.size() != 1) {
    return Status::Corruption(
        read_place(), "the current configuration " + std::to_string(current) + " is not stored");
  }
  return configs[0];
}

Result<std::vector<Configuration>> PostgresBackend::Configurations() const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t current, ReadCurrentId(reader(), read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult rows,
      reader().Exec(std::string(postgres::kConfigurationRows) + "ORDER BY c.id", read_place()));
  return ConfigurationsOf(rows, current);
}

Status PostgresBackend::PutPreparations(const std::vector<StoredPreparation>& rows) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  wrote_ = true;
  if (rows.empty()) return Status::Ok();
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  for (const StoredPreparation& row : rows) {
    MOCAPDB_RETURN_IF_ERROR(
        WritePreparation(row, place_ + ": motion " + std::to_string(row.motion_id)));
  }
  return txn.Commit();
}

Result<std::vector<int64_t>> PostgresBackend::MissingPreparations(int64_t configuration_id) const {
  PgParams config;
  config.Int64(configuration_id);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r,
                           reader().Exec(postgres::kMissingPreparations, config, read_place()));
  std::vector<int64_t> ids(r.rows());
  for (int i = 0; i < r.rows(); ++i) ids[i] = r.Int64(i, 0);
  return ids;
}

Result<std::vector<StoredPreparation>> PostgresBackend::LoadPreparations(
    int64_t configuration_id, const std::vector<int64_t>* ids, bool with_sequences) const {
  PgParams params;
  params.Int64(configuration_id);
  if (ids != nullptr) params.Int64Array(*ids);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult r,
      reader().Exec(postgres::PreparedRows(with_sequences, ids != nullptr), params, read_place()));
  std::vector<StoredPreparation> rows;
  rows.reserve(r.rows());
  for (int i = 0; i < r.rows(); ++i) {
    StoredPreparation row;
    row.motion_id = r.Int64(i, 0);
    row.configuration_id = configuration_id;
    MOCAPDB_ASSIGN_OR_RETURN(
        row.summary,
        DecodeFloats(r.Bytes(i, 1), read_place() + ": motion " + std::to_string(row.motion_id)));
    if (with_sequences) row.sequences = std::string(r.Bytes(i, 2));
    rows.push_back(std::move(row));
  }
  if (ids == nullptr) return rows;
  return postgres::InOrderOf(std::move(rows), *ids);
}

Status PostgresBackend::LockIndexes(int64_t configuration_id, std::string_view place) {
  PgParams lock;
  lock.Int64(kPgAdvisoryLockClass).Int64(configuration_id);
  return conn_.Exec("SELECT pg_advisory_xact_lock($1::int, $2::int)", lock, place).status();
}

namespace {

Status SaveIndexRow(const PgConnection& conn, const std::string& place, std::string_view table,
                    const StoredIndex& index, int part) {
  MOCAPDB_RETURN_IF_ERROR(
      RequireRow(conn, "configurations", "configuration", index.configuration_id, place));
  const bool parts = part >= 0;
  PgParams row;
  row.Int64(index.configuration_id);
  if (parts) row.Int64(part);
  row.Text(HexFingerprint(index.fingerprint)).Int64(index.points).Bytes(index.data);
  const std::string sql =
      "INSERT INTO mocapdb." + std::string(table) + " (configuration_id, " +
      (parts ? "part, " : "") + "fingerprint, points, data, saved_at) VALUES ($1, $2, $3, $4, " +
      (parts ? "$5, " : "") + std::string(kNowUtc) + ") ON CONFLICT (configuration_id" +
      (parts ? ", part" : "") +
      ") DO UPDATE SET fingerprint = excluded.fingerprint, points = excluded.points, data = "
      "excluded.data, saved_at = excluded.saved_at";
  return conn.Exec(sql, row, place).status();
}

Result<StoredIndex> LoadIndexRow(const PgConnection& conn, const std::string& place,
                                 std::string_view table, int64_t configuration_id, int part) {
  PgParams key;
  key.Int64(configuration_id);
  if (part >= 0) key.Int64(part);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r,
                           conn.Exec(postgres::IndexRow(table, part >= 0), key, place));
  postgres::IndexRowView row;
  row.found = r.rows() > 0;
  if (row.found) {
    row.fingerprint = r.Bytes(0, 0);
    row.points = r.Int64(0, 1);
    row.data = r.Bytes(0, 2);
    row.saved_at = r.Bytes(0, 3);
  }
  return postgres::DecodeIndexRow(row, configuration_id, part, place);
}

}  // namespace

Status PostgresBackend::SaveIndex(const StoredIndex& index) {
  MOCAPDB_RETURN_IF_ERROR(CheckIndexWritable());
  const std::string place = place_ + ": coarse index";
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place));
  MOCAPDB_RETURN_IF_ERROR(LockIndexes(index.configuration_id, place));
  MOCAPDB_RETURN_IF_ERROR(SaveIndexRow(conn_, place, "coarse_index", index, -1));
  return txn.Commit();
}

Result<StoredIndex> PostgresBackend::LoadIndex(int64_t configuration_id) const {
  return LoadIndexRow(reader(), read_place(), "coarse_index", configuration_id, -1);
}

Status PostgresBackend::SaveWindowIndex(const std::vector<StoredIndex>& parts) {
  MOCAPDB_RETURN_IF_ERROR(CheckIndexWritable());
  const std::string place = place_ + ": window index";
  if (parts.empty()) return Status::InvalidArgument(place, "no parts to save");
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place));
  MOCAPDB_RETURN_IF_ERROR(LockIndexes(parts[0].configuration_id, place));
  PgParams config;
  config.Int64(parts[0].configuration_id);
  MOCAPDB_RETURN_IF_ERROR(
      conn_.Exec("DELETE FROM mocapdb.window_index WHERE configuration_id = $1", config, place)
          .status());
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].configuration_id != parts[0].configuration_id) {
      return Status::InvalidArgument(place, "parts of several configurations");
    }
    MOCAPDB_RETURN_IF_ERROR(
        SaveIndexRow(conn_, place, "window_index", parts[i], static_cast<int>(i)));
  }
  return txn.Commit();
}

Result<StoredIndex> PostgresBackend::LoadWindowIndexPart(int64_t configuration_id, int part) const {
  // One snapshot: the part and the save it belongs to.
  return LoadIndexRow(reader(), read_place(), "window_index", configuration_id, part);
}

Result<std::vector<int64_t>> PostgresBackend::RunFilter(std::string_view where_sql) const {
  std::vector<std::string> keys;
  if (!IsBlank(where_sql)) {
    MOCAPDB_ASSIGN_OR_RETURN(const PgResult key_rows,
                             reader().Exec(postgres::kLabelKeys, read_place()));
    for (int i = 0; i < key_rows.rows(); ++i) keys.push_back(key_rows.Text(i, 0));
    // The caller's read-only transaction makes any write fail on the server; the timeout ends
    // a runaway expression (SET LOCAL: both end with the transaction).
    MOCAPDB_RETURN_IF_ERROR(
        reader()
            .Exec("SET LOCAL statement_timeout = " + std::to_string(kFilterTimeoutMs), read_place())
            .status());
  }
  const std::string sql = postgres::MotionFilter(keys, where_sql, schema_version_ >= 5);
  PgError error;
  Result<PgResult> r = reader().Exec(sql, PgParams(), read_place(), &error);
  if (!r.ok()) {
    if (error.sqlstate.starts_with("08")) return r.status();
    if (error.sqlstate == "42601" && error.message.find("multiple commands") != std::string::npos) {
      return Status::InvalidArgument("--where", "only one statement is allowed");
    }
    if (error.sqlstate == "57014") {
      return Status::InvalidArgument(
          "--where",
          "interrupted (ran longer than " + std::to_string(kFilterTimeoutMs / 1000) + " s)");
    }
    return Status::InvalidArgument("--where", error.message);
  }
  std::vector<int64_t> ids(r->rows());
  for (int i = 0; i < r->rows(); ++i) ids[i] = r->Int64(i, 0);
  return ids;  // the SET LOCALs end with the caller's transaction
}

Result<std::vector<MotionInfo>> PostgresBackend::ReadInfos(const std::vector<int64_t>& ids) const {
  PgParams array;
  array.Int64Array(ids);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult rows,
                           reader().Exec(postgres::kInfoRows, array, read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult labels,
                           reader().Exec(postgres::kLabelRows, array, read_place()));
  std::vector<MotionInfo> infos;
  infos.reserve(rows.rows());
  std::unordered_map<int64_t, size_t> at;
  for (int i = 0; i < rows.rows(); ++i) {
    infos.push_back(InfoOf(rows, i));
    at.emplace(infos.back().id, infos.size() - 1);
  }
  for (int i = 0; i < labels.rows(); ++i) {
    const auto it = at.find(labels.Int64(i, 0));
    if (it != at.end()) infos[it->second].labels.emplace(labels.Text(i, 1), labels.Text(i, 2));
  }
  if (schema_version_ >= 5) {
    MOCAPDB_ASSIGN_OR_RETURN(const PgResult suggested,
                             conn_.Exec(postgres::kSuggestedLabelRows, array, place_));
    for (int i = 0; i < suggested.rows(); ++i) {
      const auto it = at.find(suggested.Int64(i, 0));
      if (it == at.end()) continue;
      SuggestedLabel label;
      label.value = suggested.Text(i, 2);
      label.confidence = suggested.Double(i, 3);
      label.method = suggested.Text(i, 4);
      label.suggested_at = suggested.Text(i, 5);
      infos[it->second].suggested.emplace(suggested.Text(i, 1), std::move(label));
    }
  }
  return infos;
}

Result<std::vector<MotionInfo>> PostgresBackend::List(std::string_view where_sql) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> ids, RunFilter(where_sql));
  return ReadInfos(ids);
}

Result<std::vector<int64_t>> PostgresBackend::ListIds(std::string_view where_sql) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  return RunFilter(where_sql);
}

Result<std::map<std::string, std::vector<std::string>>> PostgresBackend::LabelValues() const {
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r, reader().Exec(postgres::kLabelValues, read_place()));
  std::map<std::string, std::vector<std::string>> out;
  for (int i = 0; i < r.rows(); ++i) out[r.Text(i, 0)].push_back(r.Text(i, 1));
  return out;
}

Result<int64_t> PostgresBackend::MotionCount() const {
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r, reader().Exec(postgres::kMotionCount, read_place()));
  return r.rows() > 0 ? r.Int64(0, 0) : 0;
}

Result<MotionInfo> PostgresBackend::Info(int64_t id) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
  if (infos.empty()) return MotionNotFound(read_place(), id);
  return std::move(infos[0]);
}

Result<MotionInfo> PostgresBackend::Resolve(std::string_view id_or_name) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  int64_t id = 0;
  if (ParseMotionId(id_or_name, &id)) {
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
    if (!infos.empty()) return std::move(infos[0]);
  }
  PgParams name;
  name.Text(id_or_name);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r,
                           reader().Exec(postgres::kIdsByName, name, read_place()));
  const std::string quoted = "\"" + std::string(id_or_name) + "\"";
  if (r.rows() == 0) return Status::NotFound(read_place(), "no motion with id or name " + quoted);
  if (r.rows() > 1) {
    std::string list;
    for (int i = 0; i < r.rows(); ++i) list += (i ? ", " : "") + std::to_string(r.Int64(i, 0));
    return Status::InvalidArgument(read_place(),
                                   "name " + quoted + " is ambiguous: motions " + list);
  }
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({r.Int64(0, 0)}));
  if (infos.empty()) return Status::Internal(read_place(), "a resolved motion vanished");
  return std::move(infos[0]);
}

Result<Motion> PostgresBackend::Load(int64_t id) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      PgTransaction txn, PgTransaction::Begin(reader(), PgTransaction::Kind::kRead, read_place()));
  PgParams key;
  key.Int64(id);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult r,
                           reader().Exec(postgres::kMotionRow, key, read_place()));
  if (r.rows() == 0) return MotionNotFound(read_place(), id);
  postgres::MotionRowView row;
  row.name = r.Bytes(0, 0);
  row.source = r.Bytes(0, 1);
  row.format = r.Bytes(0, 2);
  row.frame_rate_hz = r.Double(0, 3);
  row.frames = r.Int64(0, 4);
  row.joints = r.Int64(0, 5);
  row.channel_count = r.Int64(0, 6);
  row.definition = r.Bytes(0, 7);
  row.has_frames = !r.IsNull(0, 8);
  row.positions = r.Bytes(0, 8);
  row.channels = r.Bytes(0, 9);
  MOCAPDB_ASSIGN_OR_RETURN(
      Motion motion,
      postgres::DecodeMotionRow(row, read_place() + ": motion " + std::to_string(id)));
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
  if (!infos.empty()) motion.labels = std::move(infos[0].labels);
  return motion;
}

Status PostgresBackend::Remove(const std::vector<int64_t>& ids) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  wrote_ = true;
  if (ids.empty()) return Status::Ok();
  std::vector<int64_t> unique = ids;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  PgParams array;
  array.Int64Array(unique);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult removed,
      conn_.Exec("DELETE FROM mocapdb.motions WHERE id = ANY ($1::bigint[]) RETURNING id", array,
                 place_));
  if (static_cast<size_t>(removed.rows()) != unique.size()) {
    std::vector<int64_t> gone(removed.rows());
    for (int i = 0; i < removed.rows(); ++i) gone[i] = removed.Int64(i, 0);
    std::sort(gone.begin(), gone.end());
    for (int64_t id : unique) {
      if (!std::binary_search(gone.begin(), gone.end(), id)) return MotionNotFound(place_, id);
    }
  }
  MOCAPDB_RETURN_IF_ERROR(conn_.Exec("SAVEPOINT orphans", place_).status());
  Result<PgResult> orphans = conn_.Exec(
      "DELETE FROM mocapdb.skeletons AS s WHERE NOT EXISTS (SELECT 1 FROM mocapdb.motions AS m "
      "WHERE m.skeleton_id = s.id)",
      place_);
  MOCAPDB_RETURN_IF_ERROR(
      conn_
          .Exec(orphans.ok() ? "RELEASE SAVEPOINT orphans" : "ROLLBACK TO SAVEPOINT orphans",
                place_)
          .status());
  return txn.Commit();
}

Status PostgresBackend::SetLabel(int64_t id, std::string_view key, std::string_view value) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  wrote_ = true;
  if (key.empty()) return Status::InvalidArgument(place_, "empty label key");
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  PgParams motion;
  motion.Int64(id);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult exists,
      conn_.Exec("SELECT 1 FROM mocapdb.motions WHERE id = $1 FOR KEY SHARE", motion, place_));
  if (exists.rows() == 0) return MotionNotFound(place_, id);
  PgParams label;
  label.Int64(id).Text(key).Text(value);
  MOCAPDB_RETURN_IF_ERROR(conn_
                              .Exec("INSERT INTO mocapdb.labels (motion_id, key, value) VALUES "
                                    "($1, $2, $3) ON CONFLICT (motion_id, key) DO UPDATE SET "
                                    "value = excluded.value",
                                    label, place_)
                              .status());
  // A given label replaces a suggested one.
  PgParams drop;
  drop.Int64(id).Text(key);
  MOCAPDB_RETURN_IF_ERROR(
      conn_
          .Exec("DELETE FROM mocapdb.suggested_labels WHERE motion_id = $1 AND key = $2", drop,
                place_)
          .status());
  return txn.Commit();
}

Result<int64_t> PostgresBackend::PutSuggestedLabels(const std::vector<LabelSuggestion>& rows) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  for (const LabelSuggestion& row : rows) MOCAPDB_RETURN_IF_ERROR(ValidateSuggestion(row, place_));
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  int64_t stored = 0;
  for (const LabelSuggestion& row : rows) {
    PgParams motion;
    motion.Int64(row.motion_id);
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult exists,
        conn_.Exec("SELECT 1 FROM mocapdb.motions WHERE id = $1 FOR KEY SHARE", motion, place_));
    if (exists.rows() == 0) return MotionNotFound(place_, row.motion_id);  // rolls back
    PgParams values;
    values.Int64(row.motion_id)
        .Text(row.key)
        .Text(row.label.value)
        .Double(row.label.confidence)
        .Text(row.label.method);
    // Never over a given label: the WHERE NOT EXISTS skips the row (no row returned).
    MOCAPDB_ASSIGN_OR_RETURN(
        const PgResult written,
        conn_.Exec("INSERT INTO mocapdb.suggested_labels (motion_id, key, value, confidence, "
                   "method, suggested_at) SELECT $1, $2, $3, $4, $5, to_char(now() AT TIME ZONE "
                   "'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"') WHERE NOT EXISTS (SELECT 1 FROM "
                   "mocapdb.labels WHERE motion_id = $1 AND key = $2) ON CONFLICT (motion_id, "
                   "key) DO UPDATE SET value = excluded.value, confidence = excluded.confidence, "
                   "method = excluded.method, suggested_at = excluded.suggested_at RETURNING 1",
                   values, place_));
    stored += written.rows();
  }
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  return stored;
}

namespace {

Status NoSuggestion(std::string_view place, int64_t id, std::string_view key) {
  return Status::NotFound(place, "motion " + std::to_string(id) + " has no suggested label \"" +
                                     std::string(key) + "\"");
}

// Deletes motion `id`'s suggestion of `key` in the caller's transaction: its value, or NotFound.
Result<std::string> TakeSuggestion(const PgConnection& conn, const std::string& place, int64_t id,
                                   std::string_view key) {
  PgParams which;
  which.Int64(id).Text(key);
  MOCAPDB_ASSIGN_OR_RETURN(
      const PgResult taken,
      conn.Exec("DELETE FROM mocapdb.suggested_labels WHERE motion_id = $1 AND key = $2 "
                "RETURNING value",
                which, place));
  if (taken.rows() == 0) return NoSuggestion(place, id, key);
  return std::string(taken.Text(0, 0));
}

}  // namespace

Result<std::string> PostgresBackend::AcceptSuggestedLabel(int64_t id, std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  MOCAPDB_ASSIGN_OR_RETURN(std::string value, TakeSuggestion(conn_, place_, id, key));
  PgParams label;
  label.Int64(id).Text(key).Text(value);
  MOCAPDB_RETURN_IF_ERROR(conn_
                              .Exec("INSERT INTO mocapdb.labels (motion_id, key, value) VALUES "
                                    "($1, $2, $3) ON CONFLICT (motion_id, key) DO UPDATE SET "
                                    "value = excluded.value",
                                    label, place_)
                              .status());
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  return value;
}

Status PostgresBackend::RejectSuggestedLabel(int64_t id, std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  MOCAPDB_ASSIGN_OR_RETURN(PgTransaction txn,
                           PgTransaction::Begin(conn_, PgTransaction::Kind::kWrite, place_));
  MOCAPDB_RETURN_IF_ERROR(TakeSuggestion(conn_, place_, id, key).status());
  return txn.Commit();
}

}  // namespace mocapdb::storage::internal
