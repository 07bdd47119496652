// The archive in SQLite: see internal/sqlite_backend.h and archive.h. Reads run in a read
// transaction (one WAL snapshot), writes in one BEGIN IMMEDIATE transaction whose RAII guard rolls
// back on any early return.
#include "storage/internal/sqlite_backend.h"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#include "storage/content_hash.h"
#include "storage/internal/codec.h"
#include "storage/internal/motion_filter.h"
#include "storage/internal/prepared_rows.h"
#include "storage/internal/schema.h"
#include "storage/internal/statement.h"

namespace mocapdb::storage::internal {
namespace {

constexpr std::string_view kNowUtc = "strftime('%Y-%m-%dT%H:%M:%SZ', 'now')";

Status MotionNotFound(std::string_view place, int64_t id) {
  return Status::NotFound(place, "no motion " + std::to_string(id));
}

}  // namespace

namespace {

constexpr std::string_view kInfoColumns =
    "id, name, source, format, content_hash, frame_rate_hz, frame_count, joint_count, "
    "duration_s, skeleton_id, imported_at";

// Reads MotionInfo rows with two statements prepared once; no transaction of its own.
class InfoReader {
 public:
  // `suggestions`: the archive has the suggested_labels table (schema v5).
  static Result<InfoReader> Create(sqlite3* db, std::string_view place, bool suggestions) {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement row,
        Statement::Prepare(
            db, "SELECT " + std::string(kInfoColumns) + " FROM motions WHERE id = ?1", place));
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement labels,
        Statement::Prepare(db, "SELECT key, value FROM labels WHERE motion_id = ?1 ORDER BY key",
                           place));
    std::optional<Statement> suggested;
    if (suggestions) {
      MOCAPDB_ASSIGN_OR_RETURN(
          Statement stmt, Statement::Prepare(db,
                                             "SELECT key, value, confidence, method, suggested_at "
                                             "FROM suggested_labels WHERE motion_id = ?1",
                                             place));
      suggested.emplace(std::move(stmt));
    }
    return InfoReader(std::string(place), std::move(row), std::move(labels), std::move(suggested));
  }

  // NotFound "<place>: motion <id>" when there is no such motion.
  Result<MotionInfo> Read(int64_t id) {
    row_.Reset();
    labels_.Reset();
    MOCAPDB_RETURN_IF_ERROR(row_.BindInt64(1, id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool found, row_.Step());
    if (!found) return MotionNotFound(place_, id);
    MotionInfo info;
    info.id = row_.ColumnInt64(0);
    info.name = row_.ColumnText(1);
    info.source = row_.ColumnText(2);
    info.format = row_.ColumnText(3);
    info.content_hash = row_.ColumnText(4);
    info.frame_rate_hz = row_.ColumnDouble(5);
    info.frame_count = static_cast<int>(row_.ColumnInt64(6));
    info.joint_count = static_cast<int>(row_.ColumnInt64(7));
    info.duration_s = row_.ColumnDouble(8);
    info.skeleton_id = row_.ColumnInt64(9);
    info.imported_at = row_.ColumnText(10);
    MOCAPDB_RETURN_IF_ERROR(labels_.BindInt64(1, id));
    while (true) {
      MOCAPDB_ASSIGN_OR_RETURN(const bool row, labels_.Step());
      if (!row) break;
      info.labels.emplace(labels_.ColumnText(0), labels_.ColumnText(1));
    }
    if (suggested_) {
      suggested_->Reset();
      MOCAPDB_RETURN_IF_ERROR(suggested_->BindInt64(1, id));
      while (true) {
        MOCAPDB_ASSIGN_OR_RETURN(const bool row, suggested_->Step());
        if (!row) break;
        SuggestedLabel label;
        label.value = suggested_->ColumnText(1);
        label.confidence = suggested_->ColumnDouble(2);
        label.method = suggested_->ColumnText(3);
        label.suggested_at = suggested_->ColumnText(4);
        info.suggested.emplace(suggested_->ColumnText(0), std::move(label));
      }
    }
    return info;
  }

 private:
  InfoReader(std::string place, Statement row, Statement labels, std::optional<Statement> suggested)
      : place_(std::move(place)),
        row_(std::move(row)),
        labels_(std::move(labels)),
        suggested_(std::move(suggested)) {}
  std::string place_;
  Statement row_;
  Statement labels_;
  std::optional<Statement> suggested_;
};

Result<std::vector<int64_t>> RunFilter(sqlite3* db, std::string_view where_sql,
                                       std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(Statement stmt, CompileMotionFilter(db, where_sql, place));
  std::vector<int64_t> ids;
  while (true) {
    Result<bool> row = stmt.Step();
    // A filter that compiles may still fail while running (e.g. a runtime function error):
    // that is the user's expression too.
    if (!row.ok()) return Status::InvalidArgument("--where", sqlite3_errmsg(db));
    if (!*row) break;
    ids.push_back(stmt.ColumnInt64(0));
  }
  return ids;
}

// Deletes skeletons that no motion uses any more. Uses motions_by_skeleton.
Status DeleteOrphanSkeletons(sqlite3* db, std::string_view place) {
  return Exec(db,
              "DELETE FROM skeletons WHERE NOT EXISTS "
              "(SELECT 1 FROM motions WHERE motions.skeleton_id = skeletons.id)",
              place);
}

// Stores the skeleton row if new; returns its id.
Result<int64_t> UpsertSkeleton(sqlite3* db, const Skeleton& skeleton, std::string_view place) {
  const std::string text = EncodeSkeleton(skeleton);
  const std::string hash = ContentHash(text);
  MOCAPDB_ASSIGN_OR_RETURN(Statement insert,
                           Statement::Prepare(db,
                                              "INSERT INTO skeletons (hash, joint_count, "
                                              "channel_count, definition) VALUES (?1, ?2, ?3, ?4) "
                                              "ON CONFLICT (hash) DO NOTHING",
                                              place));
  MOCAPDB_RETURN_IF_ERROR(insert.BindText(1, hash));
  MOCAPDB_RETURN_IF_ERROR(insert.BindInt64(2, skeleton.joint_count()));
  MOCAPDB_RETURN_IF_ERROR(insert.BindInt64(3, skeleton.channel_count()));
  MOCAPDB_RETURN_IF_ERROR(insert.BindText(4, text));
  MOCAPDB_RETURN_IF_ERROR(insert.Run());
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement select,
      Statement::Prepare(db, "SELECT id, definition FROM skeletons WHERE hash = ?1", place));
  MOCAPDB_RETURN_IF_ERROR(select.BindText(1, hash));
  MOCAPDB_ASSIGN_OR_RETURN(const bool found, select.Step());
  if (!found) return Status::Internal(place, "skeleton row vanished after insert");
  if (select.ColumnText(1) != text) {
    return Status::Internal(place, "two different skeletons share the hash " + hash);
  }
  return select.ColumnInt64(0);
}

}  // namespace

void SqliteBackend::Closer::operator()(sqlite3* db) const { sqlite3_close_v2(db); }

SqliteBackend::SqliteBackend(std::filesystem::path path, std::unique_ptr<sqlite3, Closer> db,
                             bool read_only, int schema_version)
    : path_(std::move(path)),
      db_(std::move(db)),
      read_only_(read_only),
      schema_version_(schema_version) {}

SqliteBackend::~SqliteBackend() = default;

std::string SqliteBackend::Place() const { return path_.string(); }

Status SqliteBackend::CheckWritable() const {
  if (read_only_) return Status::NotSupported(Place(), "archive opened read-only");
  return Status::Ok();
}

Result<std::unique_ptr<Backend>> SqliteBackend::Open(const std::filesystem::path& path,
                                                     const OpenOptions& options) {
  const std::string place = path.string();
  std::error_code error;
  const bool exists = std::filesystem::exists(path, error);
  if (!exists && (!options.create_if_missing || options.read_only)) {
    return Status::NotFound(place, "no such archive");
  }
  const int flags = SQLITE_OPEN_NOMUTEX |
                    (options.read_only ? SQLITE_OPEN_READONLY
                                       : SQLITE_OPEN_READWRITE |
                                             (options.create_if_missing ? SQLITE_OPEN_CREATE : 0));
  sqlite3* raw = nullptr;
  int rc = sqlite3_open_v2(place.c_str(), &raw, flags, nullptr);
  std::unique_ptr<sqlite3, Closer> db(raw);  // closes even a failed open
  if (rc != SQLITE_OK) return SqliteStatus(raw, rc, place);

  // Recognise the file. The first read fails with NOTADB on a file that is not SQLite, and with
  // CANTOPEN on a read-only file system (a WAL archive's reader must create PATH-shm): a
  // read-only open then reads the file as immutable, which needs no -shm, provided no -wal file
  // holds commits the main file lacks.
  int64_t objects = 0;
  for (bool immutable : {false, true}) {
    if (immutable) {
      const std::string uri = ImmutableArchiveUri(path);
      db.reset();
      raw = nullptr;
      rc = sqlite3_open_v2(uri.c_str(), &raw, flags | SQLITE_OPEN_URI, nullptr);
      db.reset(raw);
      if (rc != SQLITE_OK) return SqliteStatus(raw, rc, place);
    }
    sqlite3_busy_timeout(raw, std::max(0, options.busy_timeout_ms));
    // Connection settings only: nothing below writes to the file until it is recognised.
    MOCAPDB_RETURN_IF_ERROR(Exec(raw, "PRAGMA foreign_keys = ON", place));
    Result<Statement> count = Statement::Prepare(raw, "SELECT count(*) FROM sqlite_schema", place);
    Result<bool> row = count.ok() ? count->Step() : Result<bool>(count.status());
    if (row.ok()) {
      objects = count->ColumnInt64(0);
      break;
    }
    const int code = sqlite3_errcode(raw) & 0xff;
    if (code == SQLITE_NOTADB) {
      return Status::Corruption(place, "not a mocapdb archive: file is not a database");
    }
    const bool wal_pending = std::filesystem::exists(place + "-wal", error);
    if (code != SQLITE_CANTOPEN || !options.read_only || immutable || wal_pending) {
      if (code == SQLITE_CANTOPEN) {
        return Status::IOError(
            place, std::string(sqlite3_errmsg(raw)) +
                       (options.read_only ? (wal_pending ? " (a read-only file system holding an "
                                                           "unfinished -wal file)"
                                                         : "")
                                          : " (is the file or its folder read-only? writing needs "
                                            "both writable)"));
      }
      return row.status();
    }
  }
  MOCAPDB_ASSIGN_OR_RETURN(int version, ReadSchemaVersion(raw, place));
  const std::string current = "v" + std::to_string(kCurrentSchemaVersion);
  if (objects == 0 && version == 0) {
    // A new (or zero-byte) database: ours to initialise, but only when asked to create.
    if (!options.create_if_missing) {
      return Status::InvalidArgument(place, "not a mocapdb archive (an empty database)");
    }
    if (options.read_only) {
      return Status::NotSupported(place, "an empty database cannot be initialised read-only");
    }
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(Statement meta,
                             Statement::Prepare(raw,
                                                "SELECT count(*) FROM sqlite_schema WHERE type = "
                                                "'table' AND name = 'meta'",
                                                place));
    MOCAPDB_ASSIGN_OR_RETURN(const bool meta_row, meta.Step());
    bool ours = meta_row && meta.ColumnInt64(0) == 1;
    if (ours) {
      Result<Statement> format =
          Statement::Prepare(raw, "SELECT value FROM meta WHERE key = 'format'", place);
      Result<bool> format_row = format.ok() ? format->Step() : Result<bool>(false);
      ours = format_row.ok() && *format_row && format->ColumnText(0) == kArchiveFormatName;
    }
    if (!ours) {
      return Status::InvalidArgument(
          place, "not a mocapdb archive (a SQLite database without meta.format = '" +
                     std::string(kArchiveFormatName) + "')");
    }
    if (version > kCurrentSchemaVersion) {
      return Status::NotSupported(
          place, "archive schema v" + std::to_string(version) + " is newer than " + current +
                     ", the newest this program knows: use a newer mocapdb");
    }
    if (version < kOldestReadableSchemaVersion && options.read_only) {
      return Status::NotSupported(place, "archive schema v" + std::to_string(version) +
                                             " is older than " + current +
                                             ": open it writable once to migrate");
    }
  }

  if (!options.read_only) {
    // WAL: readers never block the writer or each other, and each read sees one snapshot.
    // synchronous = NORMAL: in WAL mode a commit is durable against a crash of the program and
    // the archive can never be corrupted; a power loss may lose the last commits before the next
    // checkpoint. Every motion can be imported again from its source (content hashes make that
    // idempotent), so the several-fold faster commits are worth it over FULL.
    // A new archive gets 16 KiB pages (set before its first write; an existing one keeps its
    // size): a motion's blobs span a quarter as many pages, so an import makes a quarter of the
    // page writes and system calls, for about 2 % more bytes on disk (docs/speed.md).
    if (objects == 0) MOCAPDB_RETURN_IF_ERROR(Exec(raw, "PRAGMA page_size = 16384", place));
    MOCAPDB_ASSIGN_OR_RETURN(Statement wal,
                             Statement::Prepare(raw, "PRAGMA journal_mode = WAL", place));
    MOCAPDB_RETURN_IF_ERROR(wal.Run());
    MOCAPDB_RETURN_IF_ERROR(Exec(raw, "PRAGMA synchronous = NORMAL", place));
    MOCAPDB_RETURN_IF_ERROR(MigrateToCurrent(raw, place));
    MOCAPDB_ASSIGN_OR_RETURN(version, ReadSchemaVersion(raw, place));
  }
  return std::unique_ptr<Backend>(
      new SqliteBackend(path, std::move(db), options.read_only, version));
}

Result<PutResult> SqliteBackend::Put(const Motion& motion, std::string_view content_hash,
                                     const StoredPreparation* preparation) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  // Encoded before the write lock is taken: the lock is held only for SQLite's work.
  MOCAPDB_ASSIGN_OR_RETURN(const MotionBlobs blobs, ValidatedBlobs(motion, content_hash));
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn, Transaction::Begin(db_.get(), Transaction::Kind::kWrite,
                                                               Place() + ": put " + motion.name));
  MOCAPDB_ASSIGN_OR_RETURN(PutResult result,
                           PutInTransaction(motion, content_hash, preparation, blobs));
  // A skip wrote nothing: the guard ends the transaction.
  if (result.kind != PutKind::kSkipped) MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  return result;
}

namespace {

// SQLite's automatic checkpoint threshold (its default), and the WAL size beyond which PutGroups
// waits for the checkpointer so that the WAL can start again from its beginning.
constexpr int kAutoCheckpointFrames = 1000;
constexpr int kWalFramesBound = 4 * kAutoCheckpointFrames;

int RecordWalFrames(void* frames, sqlite3* /*db*/, const char* /*schema*/, int count) {
  *static_cast<int*>(frames) = count;
  return SQLITE_OK;
}

// While alive, the connection's commits record the WAL's size instead of checkpointing.
class WalHookScope {
 public:
  WalHookScope(sqlite3* db, int* frames) : db_(db) {
    sqlite3_wal_hook(db, &RecordWalFrames, frames);
  }
  ~WalHookScope() { sqlite3_wal_autocheckpoint(db_, kAutoCheckpointFrames); }
  WalHookScope(const WalHookScope&) = delete;
  WalHookScope& operator=(const WalHookScope&) = delete;

 private:
  sqlite3* db_;
};

}  // namespace

Result<std::vector<PutGroupResult>> SqliteBackend::PutGroups(
    const std::vector<std::vector<PutRequest>>& groups) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  sqlite3* db = db_.get();
  const std::string place = Place();
  // The commit's checkpoint runs on the checkpointer's thread (internal/wal_checkpointer.h);
  // when it cannot start, this connection checkpoints as usual.
  if (checkpointer_ == nullptr && place != ":memory:") {
    Result<std::unique_ptr<WalCheckpointer>> started = WalCheckpointer::Start(place);
    if (started.ok()) checkpointer_ = std::move(started).value();
  }
  std::optional<WalHookScope> hook;
  if (checkpointer_ != nullptr) {
    if (wal_frames_ >= kWalFramesBound) checkpointer_->WaitForCheckpoint();
    hook.emplace(db, &wal_frames_);
  }
  std::vector<PutGroupResult> results(groups.size());
  // Validation and encoding first: the lock is held only for SQLite's work.
  std::vector<std::vector<MotionBlobs>> blobs(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    for (size_t k = 0; k < groups[g].size(); ++k) {
      Result<MotionBlobs> encoded = ValidatedBlobs(*groups[g][k].motion, groups[g][k].content_hash);
      if (!encoded.ok()) {
        results[g].status = std::move(encoded).status();
        results[g].failed_motion = k;
        break;
      }
      blobs[g].push_back(std::move(encoded).value());
    }
  }
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  for (size_t g = 0; g < groups.size(); ++g) {
    PutGroupResult& result = results[g];
    if (!result.status.ok()) continue;
    MOCAPDB_RETURN_IF_ERROR(Exec(db, "SAVEPOINT put_group", place));
    for (size_t k = 0; k < groups[g].size(); ++k) {
      const PutRequest& request = groups[g][k];
      Result<PutResult> put =
          PutInTransaction(*request.motion, request.content_hash, request.preparation, blobs[g][k]);
      if (!put.ok()) {
        result.status = std::move(put).status();
        result.failed_motion = k;
        result.puts.clear();
        break;
      }
      result.puts.push_back(std::move(put).value());
    }
    // SQLite may have rolled the whole transaction back on an error (a full disk, an I/O
    // error): then no group is stored, and the call fails with that error.
    if (sqlite3_get_autocommit(db)) {
      return result.status.ok() ? Status::IOError(place, "the transaction was rolled back")
                                : result.status;
    }
    MOCAPDB_RETURN_IF_ERROR(Exec(
        db, result.status.ok() ? "RELEASE put_group" : "ROLLBACK TO put_group; RELEASE put_group",
        place));
  }
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  if (checkpointer_ != nullptr && wal_frames_ >= kAutoCheckpointFrames) checkpointer_->Request();
  return results;
}

Result<PutResult> SqliteBackend::PutInTransaction(const Motion& motion,
                                                  std::string_view content_hash,
                                                  const StoredPreparation* preparation,
                                                  const MotionBlobs& blobs) {
  sqlite3* db = db_.get();
  const std::string place = Place() + ": put " + motion.name;
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement same,
        Statement::Prepare(db, "SELECT id, name FROM motions WHERE content_hash = ?1", place));
    MOCAPDB_RETURN_IF_ERROR(same.BindText(1, content_hash));
    MOCAPDB_ASSIGN_OR_RETURN(const bool found, same.Step());
    if (found) {
      PutResult result;
      result.id = same.ColumnInt64(0);
      result.kind = PutKind::kSkipped;
      result.note =
          "same content as motion " + std::to_string(result.id) + " (" + same.ColumnText(1) + ")";
      return result;  // nothing written
    }
  }
  int64_t id = 0;
  if (!motion.source.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement by_source,
        Statement::Prepare(db, "SELECT id FROM motions WHERE source = ?1 ORDER BY id LIMIT 1",
                           place));
    MOCAPDB_RETURN_IF_ERROR(by_source.BindText(1, motion.source));
    MOCAPDB_ASSIGN_OR_RETURN(const bool found, by_source.Step());
    if (found) id = by_source.ColumnInt64(0);
  }
  const bool update = id != 0;
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t skeleton_id, UpsertSkeleton(db, motion.skeleton, place));

  const std::string sql =
      update ? "UPDATE motions SET name = ?1, format = ?3, content_hash = ?4, frame_rate_hz = ?5, "
               "frame_count = ?6, joint_count = ?7, channel_count = ?8, duration_s = ?9, "
               "skeleton_id = ?10, imported_at = " +
                   std::string(kNowUtc) + " WHERE id = ?11 AND source = ?2 RETURNING id"
             : "INSERT INTO motions (name, source, format, content_hash, frame_rate_hz, "
               "frame_count, joint_count, channel_count, duration_s, skeleton_id, imported_at) "
               "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, " +
                   std::string(kNowUtc) + ") RETURNING id";
  {
    MOCAPDB_ASSIGN_OR_RETURN(Statement write, Statement::Prepare(db, sql, place));
    MOCAPDB_RETURN_IF_ERROR(write.BindText(1, motion.name));
    MOCAPDB_RETURN_IF_ERROR(write.BindText(2, motion.source));
    MOCAPDB_RETURN_IF_ERROR(write.BindText(3, motion.format));
    MOCAPDB_RETURN_IF_ERROR(write.BindText(4, content_hash));
    MOCAPDB_RETURN_IF_ERROR(write.BindDouble(5, motion.frame_rate_hz));
    MOCAPDB_RETURN_IF_ERROR(write.BindInt64(6, motion.frame_count));
    MOCAPDB_RETURN_IF_ERROR(write.BindInt64(7, motion.joint_count()));
    MOCAPDB_RETURN_IF_ERROR(write.BindInt64(8, motion.skeleton.channel_count()));
    MOCAPDB_RETURN_IF_ERROR(write.BindDouble(9, motion.duration_s()));
    MOCAPDB_RETURN_IF_ERROR(write.BindInt64(10, skeleton_id));
    if (update) MOCAPDB_RETURN_IF_ERROR(write.BindInt64(11, id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, write.Step());
    if (!row) return Status::Internal(place, "the motion row was not written");
    id = write.ColumnInt64(0);
    MOCAPDB_RETURN_IF_ERROR(write.Run());  // finish the statement (RETURNING)
  }
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement frames,
        Statement::Prepare(db,
                           "INSERT INTO frames (motion_id, positions, channels) VALUES (?1, ?2, "
                           "?3) ON CONFLICT (motion_id) DO UPDATE SET positions = "
                           "excluded.positions, channels = excluded.channels",
                           place));
    MOCAPDB_RETURN_IF_ERROR(frames.BindInt64(1, id));
    MOCAPDB_RETURN_IF_ERROR(frames.BindBlobStatic(2, blobs.positions));
    MOCAPDB_RETURN_IF_ERROR(frames.BindBlobStatic(3, blobs.channels));
    MOCAPDB_RETURN_IF_ERROR(frames.Run());
  }
  if (update) {
    // The given labels are replaced, and suggestions made from the old frames dropped.
    for (const char* table : {"labels", "suggested_labels"}) {
      MOCAPDB_ASSIGN_OR_RETURN(
          Statement clear,
          Statement::Prepare(db, "DELETE FROM " + std::string(table) + " WHERE motion_id = ?1",
                             place));
      MOCAPDB_RETURN_IF_ERROR(clear.BindInt64(1, id));
      MOCAPDB_RETURN_IF_ERROR(clear.Run());
    }
  }
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement label,
        Statement::Prepare(db, "INSERT INTO labels (motion_id, key, value) VALUES (?1, ?2, ?3)",
                           place));
    MOCAPDB_RETURN_IF_ERROR(label.BindInt64(1, id));
    for (const auto& [key, value] : motion.labels) {
      label.Reset();
      MOCAPDB_RETURN_IF_ERROR(label.BindText(2, key));
      MOCAPDB_RETURN_IF_ERROR(label.BindText(3, value));
      MOCAPDB_RETURN_IF_ERROR(label.Run());
    }
  }
  if (update) {
    // Derived rows were made from the old frames: none of them is valid any more.
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement clear,
        Statement::Prepare(db, "DELETE FROM prepared WHERE motion_id = ?1", place));
    MOCAPDB_RETURN_IF_ERROR(clear.BindInt64(1, id));
    MOCAPDB_RETURN_IF_ERROR(clear.Run());
  }
  if (preparation != nullptr) {
    StoredPreparation row = *preparation;
    row.motion_id = id;
    MOCAPDB_RETURN_IF_ERROR(WritePreparation(db, row, place));
  }
  if (update) MOCAPDB_RETURN_IF_ERROR(DeleteOrphanSkeletons(db, place));
  PutResult result;
  result.id = id;
  result.kind = update ? PutKind::kUpdated : PutKind::kInserted;
  return result;
}

Result<std::vector<MotionInfo>> SqliteBackend::List(std::string_view where_sql) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> ids, RunFilter(db, where_sql, place));
  MOCAPDB_ASSIGN_OR_RETURN(InfoReader reader, InfoReader::Create(db, place, schema_version_ >= 5));
  std::vector<MotionInfo> infos;
  infos.reserve(ids.size());
  for (int64_t id : ids) {
    MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, reader.Read(id));
    infos.push_back(std::move(info));
  }
  return infos;
}

Result<std::vector<int64_t>> SqliteBackend::ListIds(std::string_view where_sql) const {
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db_.get(), Transaction::Kind::kRead, Place()));
  return RunFilter(db_.get(), where_sql, Place());
}

Result<std::map<std::string, std::vector<std::string>>> SqliteBackend::LabelValues() const {
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db_.get(), Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db_.get(), "SELECT DISTINCT key, value FROM labels ORDER BY key, value",
                         place));
  std::map<std::string, std::vector<std::string>> out;
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) break;
    out[stmt.ColumnText(0)].push_back(stmt.ColumnText(1));
  }
  return out;
}

Result<int64_t> SqliteBackend::MotionCount() const {
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db_.get(), Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(Statement stmt,
                           Statement::Prepare(db_.get(), "SELECT count(*) FROM motions", place));
  MOCAPDB_ASSIGN_OR_RETURN(bool row, stmt.Step());
  return row ? stmt.ColumnInt64(0) : 0;
}

Result<MotionInfo> SqliteBackend::Info(int64_t id) const {
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db_.get(), Transaction::Kind::kRead, Place()));
  MOCAPDB_ASSIGN_OR_RETURN(InfoReader reader,
                           InfoReader::Create(db_.get(), Place(), schema_version_ >= 5));
  return reader.Read(id);
}

Result<MotionInfo> SqliteBackend::Resolve(std::string_view id_or_name) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(InfoReader reader, InfoReader::Create(db, place, schema_version_ >= 5));
  int64_t id = 0;
  if (ParseMotionId(id_or_name, &id)) {
    Result<MotionInfo> by_id = reader.Read(id);
    if (by_id.ok() || !by_id.status().IsNotFound()) return by_id;
  }
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement by_name,
      Statement::Prepare(db, "SELECT id FROM motions WHERE name = ?1 ORDER BY id", place));
  MOCAPDB_RETURN_IF_ERROR(by_name.BindText(1, id_or_name));
  std::vector<int64_t> ids;
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, by_name.Step());
    if (!row) break;
    ids.push_back(by_name.ColumnInt64(0));
  }
  const std::string quoted = "\"" + std::string(id_or_name) + "\"";
  if (ids.empty()) return Status::NotFound(place, "no motion with id or name " + quoted);
  if (ids.size() > 1) {
    std::string list;
    for (int64_t each : ids) list += (list.empty() ? "" : ", ") + std::to_string(each);
    return Status::InvalidArgument(place, "name " + quoted + " is ambiguous: motions " + list);
  }
  return reader.Read(ids[0]);
}

Result<Motion> SqliteBackend::Load(int64_t id) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db,
                         "SELECT m.name, m.source, m.format, m.frame_rate_hz, m.frame_count, "
                         "m.joint_count, m.channel_count, s.definition, f.positions, f.channels "
                         "FROM motions AS m JOIN skeletons AS s ON s.id = m.skeleton_id "
                         "LEFT JOIN frames AS f ON f.motion_id = m.id WHERE m.id = ?1",
                         place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, id));
  MOCAPDB_ASSIGN_OR_RETURN(const bool found, stmt.Step());
  if (!found) return MotionNotFound(place, id);
  const std::string where = place + ": motion " + std::to_string(id);
  Motion motion;
  motion.name = stmt.ColumnText(0);
  motion.source = stmt.ColumnText(1);
  motion.format = stmt.ColumnText(2);
  motion.frame_rate_hz = stmt.ColumnDouble(3);
  const int64_t frames = stmt.ColumnInt64(4);
  const int64_t joints = stmt.ColumnInt64(5);
  const int64_t channel_count = stmt.ColumnInt64(6);
  MOCAPDB_ASSIGN_OR_RETURN(motion.skeleton, DecodeSkeleton(stmt.ColumnText(7), where));
  if (motion.skeleton.joint_count() != joints || motion.skeleton.channel_count() != channel_count) {
    return Status::Corruption(where,
                              "the skeleton has " + std::to_string(motion.skeleton.joint_count()) +
                                  " joints and " + std::to_string(motion.skeleton.channel_count()) +
                                  " channels, the row says " + std::to_string(joints) + " and " +
                                  std::to_string(channel_count));
  }
  if (stmt.ColumnIsNull(8) || frames < 0) return Status::Corruption(where, "no frames row");
  motion.frame_count = static_cast<int>(frames);
  MOCAPDB_ASSIGN_OR_RETURN(motion.positions, DecodePositions(stmt.ColumnBlob(8), motion.frame_count,
                                                             static_cast<int>(3 * joints), where));
  MOCAPDB_ASSIGN_OR_RETURN(
      motion.channels,
      DecodeChannels(stmt.ColumnBlob(9), static_cast<size_t>(frames * channel_count), where));
  MOCAPDB_ASSIGN_OR_RETURN(InfoReader reader, InfoReader::Create(db, place, schema_version_ >= 5));
  MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, reader.Read(id));
  motion.labels = std::move(info.labels);
  return motion;
}

Status SqliteBackend::Remove(const std::vector<int64_t>& ids) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  if (ids.empty()) return Status::Ok();
  std::vector<int64_t> unique = ids;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement remove,
      Statement::Prepare(db, "DELETE FROM motions WHERE id = ?1 RETURNING id", place));
  for (int64_t id : unique) {
    remove.Reset();
    MOCAPDB_RETURN_IF_ERROR(remove.BindInt64(1, id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool removed, remove.Step());
    if (!removed) return MotionNotFound(place, id);  // rolls back the ones before
    MOCAPDB_RETURN_IF_ERROR(remove.Run());
  }
  MOCAPDB_RETURN_IF_ERROR(DeleteOrphanSkeletons(db, place));
  return txn.Commit();
}

Status SqliteBackend::SetLabel(int64_t id, std::string_view key, std::string_view value) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  const std::string place = Place();
  if (key.empty()) return Status::InvalidArgument(place, "empty label key");
  sqlite3* db = db_.get();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_ASSIGN_OR_RETURN(Statement exists,
                           Statement::Prepare(db, "SELECT 1 FROM motions WHERE id = ?1", place));
  MOCAPDB_RETURN_IF_ERROR(exists.BindInt64(1, id));
  MOCAPDB_ASSIGN_OR_RETURN(const bool found, exists.Step());
  if (!found) return MotionNotFound(place, id);
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement upsert,
      Statement::Prepare(db,
                         "INSERT INTO labels (motion_id, key, value) VALUES (?1, ?2, ?3) "
                         "ON CONFLICT (motion_id, key) DO UPDATE SET value = excluded.value",
                         place));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindInt64(1, id));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindText(2, key));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindText(3, value));
  MOCAPDB_RETURN_IF_ERROR(upsert.Run());
  // A given label replaces a suggested one.
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement drop,
      Statement::Prepare(db, "DELETE FROM suggested_labels WHERE motion_id = ?1 AND key = ?2",
                         place));
  MOCAPDB_RETURN_IF_ERROR(drop.BindInt64(1, id));
  MOCAPDB_RETURN_IF_ERROR(drop.BindText(2, key));
  MOCAPDB_RETURN_IF_ERROR(drop.Run());
  return txn.Commit();
}

Result<int64_t> SqliteBackend::PutSuggestedLabels(const std::vector<LabelSuggestion>& rows) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  const std::string place = Place();
  for (const LabelSuggestion& row : rows) MOCAPDB_RETURN_IF_ERROR(ValidateSuggestion(row, place));
  sqlite3* db = db_.get();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_ASSIGN_OR_RETURN(Statement exists,
                           Statement::Prepare(db, "SELECT 1 FROM motions WHERE id = ?1", place));
  // Never over a given label: the WHERE NOT EXISTS skips the row (no change counted).
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement upsert,
      Statement::Prepare(db,
                         "INSERT INTO suggested_labels (motion_id, key, value, confidence, method, "
                         "suggested_at) SELECT ?1, ?2, ?3, ?4, ?5, " +
                             std::string(kNowUtc) +
                             " WHERE NOT EXISTS (SELECT 1 FROM labels WHERE motion_id = ?1 AND "
                             "key = ?2) ON CONFLICT (motion_id, key) DO UPDATE SET value = "
                             "excluded.value, confidence = excluded.confidence, method = "
                             "excluded.method, suggested_at = excluded.suggested_at",
                         place));
  int64_t stored = 0;
  for (const LabelSuggestion& row : rows) {
    exists.Reset();
    MOCAPDB_RETURN_IF_ERROR(exists.BindInt64(1, row.motion_id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool found, exists.Step());
    if (!found) return MotionNotFound(place, row.motion_id);  // rolls back the rows before
    upsert.Reset();
    MOCAPDB_RETURN_IF_ERROR(upsert.BindInt64(1, row.motion_id));
    MOCAPDB_RETURN_IF_ERROR(upsert.BindText(2, row.key));
    MOCAPDB_RETURN_IF_ERROR(upsert.BindText(3, row.label.value));
    MOCAPDB_RETURN_IF_ERROR(upsert.BindDouble(4, row.label.confidence));
    MOCAPDB_RETURN_IF_ERROR(upsert.BindText(5, row.label.method));
    MOCAPDB_RETURN_IF_ERROR(upsert.Run());
    stored += sqlite3_changes(db);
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
Result<std::string> TakeSuggestion(sqlite3* db, const std::string& place, int64_t id,
                                   std::string_view key) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement take,
      Statement::Prepare(db,
                         "DELETE FROM suggested_labels WHERE motion_id = ?1 AND key = ?2 "
                         "RETURNING value",
                         place));
  MOCAPDB_RETURN_IF_ERROR(take.BindInt64(1, id));
  MOCAPDB_RETURN_IF_ERROR(take.BindText(2, key));
  MOCAPDB_ASSIGN_OR_RETURN(const bool found, take.Step());
  if (!found) return NoSuggestion(place, id, key);
  std::string value = take.ColumnText(0);
  MOCAPDB_RETURN_IF_ERROR(take.Run());
  return value;
}

}  // namespace

Result<std::string> SqliteBackend::AcceptSuggestedLabel(int64_t id, std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  const std::string place = Place();
  sqlite3* db = db_.get();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_ASSIGN_OR_RETURN(std::string value, TakeSuggestion(db, place, id, key));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement upsert,
      Statement::Prepare(db,
                         "INSERT INTO labels (motion_id, key, value) VALUES (?1, ?2, ?3) "
                         "ON CONFLICT (motion_id, key) DO UPDATE SET value = excluded.value",
                         place));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindInt64(1, id));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindText(2, key));
  MOCAPDB_RETURN_IF_ERROR(upsert.BindText(3, value));
  MOCAPDB_RETURN_IF_ERROR(upsert.Run());
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  return value;
}

Status SqliteBackend::RejectSuggestedLabel(int64_t id, std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  const std::string place = Place();
  sqlite3* db = db_.get();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_RETURN_IF_ERROR(TakeSuggestion(db, place, id, key).status());
  return txn.Commit();
}

}  // namespace mocapdb::storage::internal
