// SQL against an archive with the similarity functions: see sql_runner.h.
#include "python/src/sql_runner.h"

#include <sqlite3.h>

#include <memory>

#include "sql/sqlite_functions.h"

namespace mocapdb::python {
namespace {

struct Closer {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct Finalizer {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};

Status SqlError(sqlite3* db, int rc, int statement, const std::string& path, bool write) {
  std::string message = "statement " + std::to_string(statement) + ": " + sqlite3_errmsg(db);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Status::Busy(path, "sql: " + message);
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Status::Corruption(path, "sql: " + message);
    case SQLITE_IOERR:
    case SQLITE_FULL:
      return Status::IOError(path, "sql: " + message);
    case SQLITE_READONLY:
      if (!write) message += " (read-only: pass write=True to change the archive)";
      break;
    default:
      break;
  }
  return Status::InvalidArgument("sql", message);
}

SqlValue Column(sqlite3_stmt* stmt, int c) {
  switch (sqlite3_column_type(stmt, c)) {
    case SQLITE_INTEGER:
      return static_cast<int64_t>(sqlite3_column_int64(stmt, c));
    case SQLITE_FLOAT:
      return sqlite3_column_double(stmt, c);
    case SQLITE_TEXT:
      return std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, c)),
                         static_cast<size_t>(sqlite3_column_bytes(stmt, c)));
    case SQLITE_BLOB: {
      const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt, c));
      return SqlBlob{std::string(data, static_cast<size_t>(sqlite3_column_bytes(stmt, c)))};
    }
    default:
      return std::monostate{};
  }
}

Result<SqlRows> RunScript(sqlite3* db, const std::string& sql, const std::string& path,
                          bool write) {
  SqlRows last;
  const char* tail = sql.c_str();
  const char* end = tail + sql.size();
  int number = 0;
  while (tail < end) {
    sqlite3_stmt* raw = nullptr;
    const char* next = nullptr;
    const int rc = sqlite3_prepare_v2(db, tail, static_cast<int>(end - tail), &raw, &next);
    if (rc != SQLITE_OK) return SqlError(db, rc, number + 1, path, write);
    if (raw == nullptr) break;  // only whitespace or comments were left
    std::unique_ptr<sqlite3_stmt, Finalizer> stmt(raw);
    ++number;
    tail = next;
    const int columns = sqlite3_column_count(raw);
    SqlRows set;
    for (int c = 0; c < columns; ++c) set.columns.push_back(sqlite3_column_name(raw, c));
    int step;
    while ((step = sqlite3_step(raw)) == SQLITE_ROW) {
      std::vector<SqlValue> row;
      for (int c = 0; c < columns; ++c) row.push_back(Column(raw, c));
      set.rows.push_back(std::move(row));
    }
    if (step != SQLITE_DONE) return SqlError(db, step, number, path, write);
    if (columns > 0) last = std::move(set);
  }
  return last;
}

}  // namespace

Result<SqlRows> RunSql(const std::string& archive_path, const std::string& sql, bool write) {
  sqlite3* raw = nullptr;
  const int flags = (write ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(archive_path.c_str(), &raw, flags, nullptr);
  std::unique_ptr<sqlite3, Closer> db(raw);
  if (rc != SQLITE_OK) {
    return Status::IOError(archive_path, raw ? sqlite3_errmsg(raw) : "cannot open");
  }
  sqlite3_busy_timeout(raw, 5000);
  sqlite3_extended_result_codes(raw, 1);
  sqlite3_db_config(raw, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
  sqlite3_exec(raw, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
  if (!write) sqlite3_exec(raw, "PRAGMA query_only = ON", nullptr, nullptr, nullptr);
  MOCAPDB_RETURN_IF_ERROR(sql::RegisterSqlFunctions(raw));
  if (write) {
    const int begin = sqlite3_exec(raw, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    if (begin != SQLITE_OK) return SqlError(raw, begin, 0, archive_path, write);
  }
  Result<SqlRows> rows = RunScript(raw, sql, archive_path, write);
  if (!rows.ok()) {
    if (!sqlite3_get_autocommit(raw)) sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
    return rows;
  }
  if (write) {
    const int commit = sqlite3_exec(raw, "COMMIT", nullptr, nullptr, nullptr);
    if (commit != SQLITE_OK) {
      sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
      return SqlError(raw, commit, 0, archive_path, write);
    }
  }
  return rows;
}

}  // namespace mocapdb::python
