// Stored preparation: configurations, prepared rows and the persisted coarse index (see the
// "Configurations", "Stored preparations" and "persisted coarse index" parts of archive.h, and
// schema v3 in schema.cc). Storage keeps these bytes opaque: what they mean is the sql/ layer's.
#include <sqlite3.h>

#include <algorithm>
#include <bit>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "storage/internal/prepared_rows.h"
#include "storage/internal/sqlite_backend.h"
#include "storage/internal/statement.h"

namespace mocapdb::storage::internal {

std::string EncodeFloats(const std::vector<float>& values) {
  static_assert(std::endian::native == std::endian::little, "float32 blobs are little-endian");
  std::string out(values.size() * sizeof(float), '\0');
  if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  return out;
}

Result<std::vector<float>> DecodeFloats(std::string_view bytes, std::string_view place) {
  if (bytes.size() % sizeof(float) != 0) {
    return Status::Corruption(
        place, "summary blob has " + std::to_string(bytes.size()) + " bytes, not a multiple of 4");
  }
  std::vector<float> out(bytes.size() / sizeof(float));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

namespace {

Result<bool> RowExists(sqlite3* db, const char* sql, int64_t id, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(Statement stmt, Statement::Prepare(db, sql, place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, id));
  return stmt.Step();
}

}  // namespace

Status WritePreparation(sqlite3* db, const StoredPreparation& row, std::string_view place) {
  const std::string where = std::string(place) + ": preparation";
  if (row.summary.empty()) return Status::InvalidArgument(where, "empty summary");
  MOCAPDB_ASSIGN_OR_RETURN(
      const bool config,
      RowExists(db, "SELECT 1 FROM configurations WHERE id = ?1", row.configuration_id, where));
  if (!config) {
    return Status::InvalidArgument(where,
                                   "no configuration " + std::to_string(row.configuration_id));
  }
  MOCAPDB_ASSIGN_OR_RETURN(const bool motion, RowExists(db, "SELECT 1 FROM motions WHERE id = ?1",
                                                        row.motion_id, where));
  if (!motion) return Status::InvalidArgument(where, "no motion " + std::to_string(row.motion_id));
  const std::string summary = EncodeFloats(row.summary);
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement insert,
      Statement::Prepare(db,
                         "INSERT INTO prepared (motion_id, configuration_id, sequences, summary) "
                         "VALUES (?1, ?2, ?3, ?4) ON CONFLICT (configuration_id, motion_id) DO "
                         "UPDATE SET sequences = excluded.sequences, summary = excluded.summary",
                         where));
  MOCAPDB_RETURN_IF_ERROR(insert.BindInt64(1, row.motion_id));
  MOCAPDB_RETURN_IF_ERROR(insert.BindInt64(2, row.configuration_id));
  MOCAPDB_RETURN_IF_ERROR(insert.BindBlobStatic(3, row.sequences));
  MOCAPDB_RETURN_IF_ERROR(insert.BindBlobStatic(4, summary));
  return insert.Run();
}

namespace {

constexpr std::string_view kCurrentKey = "current_configuration";

// Reads configuration rows (id, key, created_at, prepared count) of `sql`, whose ?1 may be bound
// by `bind_id` (when nonzero). `current_id` marks the current one.
Result<std::vector<Configuration>> ReadConfigurations(sqlite3* db, const std::string& sql,
                                                      int64_t bind_id, int64_t current_id,
                                                      std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(Statement stmt, Statement::Prepare(db, sql, place));
  if (bind_id != 0) MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, bind_id));
  std::vector<Configuration> out;
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) break;
    Configuration c;
    c.id = stmt.ColumnInt64(0);
    c.key = stmt.ColumnText(1);
    c.created_at = stmt.ColumnText(2);
    c.prepared = stmt.ColumnInt64(3);
    c.current = c.id == current_id;
    out.push_back(std::move(c));
  }
  return out;
}

constexpr const char* kConfigColumns =
    "SELECT c.id, c.key, c.created_at, (SELECT count(*) FROM prepared AS p WHERE "
    "p.configuration_id = c.id) FROM configurations AS c ";

// meta.current_configuration as an id; 0 when unset.
Result<int64_t> ReadCurrentId(sqlite3* db, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db, "SELECT CAST(value AS INTEGER) FROM meta WHERE key = ?1", place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindText(1, kCurrentKey));
  MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
  return row ? stmt.ColumnInt64(0) : 0;
}

std::string HexFingerprint(uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016" PRIx64, value);
  return text;
}

}  // namespace

Result<Configuration> SqliteBackend::SetCurrentConfiguration(std::string_view key) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  const std::string place = Place() + ": configuration";
  if (key.empty()) return Status::InvalidArgument(place, "empty configuration key");
  sqlite3* db = db_.get();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement insert,
        Statement::Prepare(db,
                           "INSERT INTO configurations (key, created_at) VALUES (?1, "
                           "strftime('%Y-%m-%dT%H:%M:%SZ', 'now')) ON CONFLICT (key) DO NOTHING",
                           place));
    MOCAPDB_RETURN_IF_ERROR(insert.BindText(1, key));
    MOCAPDB_RETURN_IF_ERROR(insert.Run());
  }
  int64_t id = 0;
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement select,
        Statement::Prepare(db, "SELECT id FROM configurations WHERE key = ?1", place));
    MOCAPDB_RETURN_IF_ERROR(select.BindText(1, key));
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, select.Step());
    if (!row) return Status::Internal(place, "configuration row vanished after insert");
    id = select.ColumnInt64(0);
  }
  {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement set,
        Statement::Prepare(db,
                           "INSERT INTO meta (key, value) VALUES (?1, ?2) ON CONFLICT (key) DO "
                           "UPDATE SET value = excluded.value",
                           place));
    MOCAPDB_RETURN_IF_ERROR(set.BindText(1, kCurrentKey));
    MOCAPDB_RETURN_IF_ERROR(set.BindText(2, std::to_string(id)));
    MOCAPDB_RETURN_IF_ERROR(set.Run());
  }
  MOCAPDB_ASSIGN_OR_RETURN(
      std::vector<Configuration> rows,
      ReadConfigurations(db, std::string(kConfigColumns) + "WHERE c.id = ?1", id, id, place));
  MOCAPDB_RETURN_IF_ERROR(txn.Commit());
  if (rows.size() != 1) return Status::Internal(place, "configuration row not found");
  return rows[0];
}

Result<Configuration> SqliteBackend::CurrentConfiguration() const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t current, ReadCurrentId(db, place));
  if (current == 0) return Status::NotFound(place, "no current configuration");
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<Configuration> rows,
                           ReadConfigurations(db, std::string(kConfigColumns) + "WHERE c.id = ?1",
                                              current, current, place));
  if (rows.size() != 1) {
    return Status::Corruption(
        place, "the current configuration " + std::to_string(current) + " is not stored");
  }
  return rows[0];
}

Result<std::vector<Configuration>> SqliteBackend::Configurations() const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t current, ReadCurrentId(db, place));
  return ReadConfigurations(db, std::string(kConfigColumns) + "ORDER BY c.id", 0, current, place);
}

Status SqliteBackend::PutPreparations(const std::vector<StoredPreparation>& rows) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  if (rows.empty()) return Status::Ok();
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  for (const StoredPreparation& row : rows) {
    MOCAPDB_RETURN_IF_ERROR(
        WritePreparation(db, row, place + ": motion " + std::to_string(row.motion_id)));
  }
  return txn.Commit();
}

Result<std::vector<int64_t>> SqliteBackend::MissingPreparations(int64_t configuration_id) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db,
                         "SELECT m.id FROM motions AS m WHERE NOT EXISTS (SELECT 1 FROM prepared "
                         "AS p WHERE p.configuration_id = ?1 AND p.motion_id = m.id) ORDER BY m.id",
                         place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, configuration_id));
  std::vector<int64_t> ids;
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) break;
    ids.push_back(stmt.ColumnInt64(0));
  }
  return ids;
}

Result<std::vector<StoredPreparation>> SqliteBackend::LoadPreparations(
    int64_t configuration_id, const std::vector<int64_t>* ids, bool with_sequences) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  const std::string columns =
      with_sequences ? "motion_id, summary, sequences" : "motion_id, summary";
  std::vector<StoredPreparation> out;
  auto read_row = [&](const Statement& stmt) -> Status {
    StoredPreparation row;
    row.motion_id = stmt.ColumnInt64(0);
    row.configuration_id = configuration_id;
    MOCAPDB_ASSIGN_OR_RETURN(
        row.summary,
        DecodeFloats(stmt.ColumnBlob(1), place + ": motion " + std::to_string(row.motion_id)));
    if (with_sequences) row.sequences = std::string(stmt.ColumnBlob(2));
    out.push_back(std::move(row));
    return Status::Ok();
  };
  if (ids == nullptr) {
    MOCAPDB_ASSIGN_OR_RETURN(
        Statement stmt,
        Statement::Prepare(
            db,
            "SELECT " + columns + " FROM prepared WHERE configuration_id = ?1 ORDER BY motion_id",
            place));
    MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, configuration_id));
    while (true) {
      MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
      if (!row) break;
      MOCAPDB_RETURN_IF_ERROR(read_row(stmt));
    }
    return out;
  }
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(
          db, "SELECT " + columns + " FROM prepared WHERE configuration_id = ?1 AND motion_id = ?2",
          place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, configuration_id));
  out.reserve(ids->size());
  for (int64_t id : *ids) {
    stmt.Reset();
    MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(2, id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (row) MOCAPDB_RETURN_IF_ERROR(read_row(stmt));
  }
  return out;
}

Result<std::vector<StoredPreparation>> SqliteBackend::LoadSequencePrefixes(
    int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
    const Archive::PrefixLength& prefix_length) const {
  sqlite3* db = db_.get();
  const std::string place = Place();
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kRead, place));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(
          db, "SELECT id FROM prepared WHERE configuration_id = ?1 AND motion_id = ?2", place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, configuration_id));
  // One incremental-blob handle moved from row to row (sqlite3_blob_reopen): reading a prefix
  // walks the row's overflow chain only as far as the prefix reaches.
  std::unique_ptr<sqlite3_blob, int (*)(sqlite3_blob*)> blob(nullptr, sqlite3_blob_close);
  std::vector<StoredPreparation> out;
  out.reserve(ids.size());
  for (int64_t id : ids) {
    stmt.Reset();
    MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(2, id));
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) continue;
    const sqlite3_int64 rowid = stmt.ColumnInt64(0);
    const std::string where = place + ": motion " + std::to_string(id);
    int rc;
    if (blob == nullptr) {
      sqlite3_blob* opened = nullptr;
      rc = sqlite3_blob_open(db, "main", "prepared", "sequences", rowid, 0, &opened);
      blob.reset(opened);
    } else {
      rc = sqlite3_blob_reopen(blob.get(), rowid);
    }
    if (rc != SQLITE_OK) return SqliteStatus(db, rc, where);
    const size_t size = static_cast<size_t>(sqlite3_blob_bytes(blob.get()));
    StoredPreparation prepared;
    prepared.motion_id = id;
    prepared.configuration_id = configuration_id;
    const size_t head = std::min(size, head_bytes);
    prepared.sequences.resize(head);
    rc = sqlite3_blob_read(blob.get(), prepared.sequences.data(), static_cast<int>(head), 0);
    if (rc != SQLITE_OK) return SqliteStatus(db, rc, where);
    const size_t want = std::min(size, prefix_length(prepared.sequences, size));
    if (want > head) {
      prepared.sequences.resize(want);
      rc = sqlite3_blob_read(blob.get(), prepared.sequences.data() + head,
                             static_cast<int>(want - head), static_cast<int>(head));
      if (rc != SQLITE_OK) return SqliteStatus(db, rc, where);
    } else {
      prepared.sequences.resize(want);
    }
    out.push_back(std::move(prepared));
  }
  return out;
}

namespace {

Status SaveIndexRow(sqlite3* db, const std::string& place, std::string_view table,
                    const StoredIndex& index, int part) {
  MOCAPDB_ASSIGN_OR_RETURN(
      const bool config,
      RowExists(db, "SELECT 1 FROM configurations WHERE id = ?1", index.configuration_id, place));
  if (!config) {
    return Status::InvalidArgument(place,
                                   "no configuration " + std::to_string(index.configuration_id));
  }
  const bool parts = part >= 0;
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(
          db,
          "INSERT INTO " + std::string(table) + " (configuration_id, " + (parts ? "part, " : "") +
              "fingerprint, points, data, saved_at) VALUES (?1, ?2, ?3, ?4, " +
              (parts ? "?5, " : "") +
              "strftime('%Y-%m-%dT%H:%M:%SZ', 'now')) ON CONFLICT (configuration_id" +
              (parts ? ", part" : "") +
              ") DO UPDATE SET fingerprint = excluded.fingerprint, points = "
              "excluded.points, data = excluded.data, saved_at = excluded.saved_at",
          place));
  int column = 1;
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(column++, index.configuration_id));
  if (parts) MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(column++, part));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindText(column++, HexFingerprint(index.fingerprint)));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(column++, index.points));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindBlobStatic(column++, index.data));
  return stmt.Run();
}

// `part` < 0: the coarse_index table (no part column).
Result<StoredIndex> LoadIndexRow(sqlite3* db, const std::string& place, std::string_view table,
                                 int64_t configuration_id, int part) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db,
                         "SELECT fingerprint, points, data, saved_at FROM " + std::string(table) +
                             " WHERE configuration_id = ?1" + (part >= 0 ? " AND part = ?2" : ""),
                         place));
  MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(1, configuration_id));
  if (part >= 0) MOCAPDB_RETURN_IF_ERROR(stmt.BindInt64(2, part));
  MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
  if (!row) {
    return Status::NotFound(
        place, part >= 0 ? "no stored window index part " + std::to_string(part) +
                               " for configuration " + std::to_string(configuration_id)
                         : "no stored index for configuration " + std::to_string(configuration_id));
  }
  StoredIndex out;
  out.configuration_id = configuration_id;
  const std::string hex = stmt.ColumnText(0);
  char* end = nullptr;
  out.fingerprint = std::strtoull(hex.c_str(), &end, 16);
  if (hex.size() != 16 || end != hex.c_str() + hex.size()) {
    // An unreadable fingerprint can match nothing: the reader then rebuilds.
    out.fingerprint = 0;
  }
  out.points = stmt.ColumnInt64(1);
  out.data = std::string(stmt.ColumnBlob(2));
  out.saved_at = stmt.ColumnText(3);
  return out;
}

}  // namespace

Status SqliteBackend::SaveIndex(const StoredIndex& index) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  sqlite3* db = db_.get();
  const std::string place = Place() + ": coarse index";
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_RETURN_IF_ERROR(SaveIndexRow(db, place, "coarse_index", index, -1));
  return txn.Commit();
}

Result<StoredIndex> SqliteBackend::LoadIndex(int64_t configuration_id) const {
  return LoadIndexRow(db_.get(), Place(), "coarse_index", configuration_id, -1);
}

Status SqliteBackend::SaveWindowIndex(const std::vector<StoredIndex>& parts) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  sqlite3* db = db_.get();
  const std::string place = Place() + ": window index";
  if (parts.empty()) return Status::InvalidArgument(place, "no parts to save");
  MOCAPDB_ASSIGN_OR_RETURN(Transaction txn,
                           Transaction::Begin(db, Transaction::Kind::kWrite, place));
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement clear,
      Statement::Prepare(db, "DELETE FROM window_index WHERE configuration_id = ?1", place));
  MOCAPDB_RETURN_IF_ERROR(clear.BindInt64(1, parts[0].configuration_id));
  MOCAPDB_RETURN_IF_ERROR(clear.Run());
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].configuration_id != parts[0].configuration_id) {
      return Status::InvalidArgument(place, "parts of several configurations");
    }
    MOCAPDB_RETURN_IF_ERROR(SaveIndexRow(db, place, "window_index", parts[i], static_cast<int>(i)));
  }
  return txn.Commit();
}

Result<StoredIndex> SqliteBackend::LoadWindowIndexPart(int64_t configuration_id, int part) const {
  if (schema_version_ < 4) {
    // A v3 archive opened read-only (writable opens migrate): it has no window_index table.
    return Status::NotFound(Place(), "no stored window index part " + std::to_string(part) +
                                         " for configuration " + std::to_string(configuration_id) +
                                         " (schema v" + std::to_string(schema_version_) + ")");
  }
  return LoadIndexRow(db_.get(), Place(), "window_index", configuration_id, part);
}

}  // namespace mocapdb::storage::internal
