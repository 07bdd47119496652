// RAII wrappers over the SQLite C API: see internal/statement.h.
#include "storage/internal/statement.h"

#include <sqlite3.h>

#include <utility>

namespace mocapdb::storage::internal {

Status SqliteStatus(sqlite3* db, int rc, std::string_view place) {
  const char* text = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  // sqlite3_errmsg describes the most recent failure on `db`; when it reports success the code
  // came from elsewhere (e.g. a finalize), so fall back to the code's generic text.
  if (db != nullptr && sqlite3_errcode(db) == SQLITE_OK) text = sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_OK:
    case SQLITE_ROW:
    case SQLITE_DONE:
      return Status::Internal(place, "SQLite reported success as a failure");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Status::Busy(place, text);
    case SQLITE_READONLY:
      return Status::NotSupported(place, text);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Status::Corruption(place, text);
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_NOLFS:
    case SQLITE_PROTOCOL:
      return Status::IOError(place, text);
    case SQLITE_CONSTRAINT:
    case SQLITE_TOOBIG:
    case SQLITE_RANGE:
    case SQLITE_MISMATCH:
      return Status::InvalidArgument(place, text);
    default:
      return Status::Internal(place, text);
  }
}

Status Exec(sqlite3* db, std::string_view sql, std::string_view place) {
  const std::string text(sql);
  const int rc = sqlite3_exec(db, text.c_str(), nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, place);
  return Status::Ok();
}

Result<Statement> Statement::Prepare(sqlite3* db, std::string_view sql, std::string_view place) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, place);
  return Statement(db, stmt, std::string(place));
}

Statement::Statement(sqlite3* db, sqlite3_stmt* stmt, std::string place)
    : db_(db), stmt_(stmt), place_(std::move(place)) {}

Statement::Statement(Statement&& other) noexcept
    : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)), place_(std::move(other.place_)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    db_ = other.db_;
    stmt_ = std::exchange(other.stmt_, nullptr);
    place_ = std::move(other.place_);
  }
  return *this;
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Status Statement::BindInt64(int index, std::int64_t value) {
  const int rc = sqlite3_bind_int64(stmt_, index, value);
  return rc == SQLITE_OK ? Status::Ok() : SqliteStatus(db_, rc, place_);
}

Status Statement::BindDouble(int index, double value) {
  const int rc = sqlite3_bind_double(stmt_, index, value);
  return rc == SQLITE_OK ? Status::Ok() : SqliteStatus(db_, rc, place_);
}

Status Statement::BindText(int index, std::string_view value) {
  const int rc =
      sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  return rc == SQLITE_OK ? Status::Ok() : SqliteStatus(db_, rc, place_);
}

Status Statement::BindBlobStatic(int index, std::string_view bytes) {
  // A zero-length blob must not bind as NULL (the columns are NOT NULL): give a non-null pointer.
  static const char kEmpty = 0;
  const char* data = bytes.empty() ? &kEmpty : bytes.data();
  const int rc = sqlite3_bind_blob64(stmt_, index, data, bytes.size(), SQLITE_STATIC);
  return rc == SQLITE_OK ? Status::Ok() : SqliteStatus(db_, rc, place_);
}

Result<bool> Statement::Step() {
  if (stmt_ == nullptr) return false;
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteStatus(db_, rc, place_);
}

Status Statement::Run() {
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, Step());
    if (!row) return Status::Ok();
  }
}

void Statement::Reset() { sqlite3_reset(stmt_); }

std::int64_t Statement::ColumnInt64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}

double Statement::ColumnDouble(int column) const { return sqlite3_column_double(stmt_, column); }

std::string Statement::ColumnText(int column) const {
  const unsigned char* text = sqlite3_column_text(stmt_, column);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text),
                     static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
}

std::string_view Statement::ColumnBlob(int column) const {
  const void* data = sqlite3_column_blob(stmt_, column);
  if (data == nullptr) return {};
  return std::string_view(static_cast<const char*>(data),
                          static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
}

bool Statement::ColumnIsNull(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

Result<Transaction> Transaction::Begin(sqlite3* db, Kind kind, std::string_view place) {
  // A read inside a transaction someone else opened (the sql/ layer) already has its snapshot.
  if (kind == Kind::kRead && !sqlite3_get_autocommit(db)) return Transaction(nullptr, "");
  MOCAPDB_RETURN_IF_ERROR(Exec(db, kind == Kind::kWrite ? "BEGIN IMMEDIATE" : "BEGIN", place));
  return Transaction(db, std::string(place));
}

Transaction::Transaction(Transaction&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), place_(std::move(other.place_)) {}

Transaction::~Transaction() {
  if (db_ != nullptr && !sqlite3_get_autocommit(db_)) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

Status Transaction::Commit() {
  if (db_ == nullptr) return Status::Internal(place_, "commit of a finished transaction");
  MOCAPDB_RETURN_IF_ERROR(Exec(db_, "COMMIT", place_));
  db_ = nullptr;
  return Status::Ok();
}

}  // namespace mocapdb::storage::internal
