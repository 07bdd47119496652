// File: storage/internal/statement.h
//
// Private to storage/: thin RAII wrappers over the SQLite C API so that archive code reads as a
// sequence of checked steps. Statement owns one prepared statement; Transaction owns one
// BEGIN ... COMMIT and rolls back when it goes out of scope uncommitted; SqliteStatus turns a
// SQLite result code into a Status that carries sqlite3_errmsg and a place (the archive path and
// the operation). sqlite3.h stays in the .cc (house rule 2): the handles are forward-declared.
// Not thread-safe: a Statement belongs to the thread that owns its connection.
#ifndef MOCAPDB_STORAGE_INTERNAL_STATEMENT_H_
#define MOCAPDB_STORAGE_INTERNAL_STATEMENT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "model/status.h"

struct sqlite3;
struct sqlite3_stmt;

namespace mocapdb::storage::internal {

// Maps a SQLite result code to a Status with message "place: <sqlite3_errmsg(db)>":
// BUSY/LOCKED -> Busy; READONLY -> NotSupported; CORRUPT/NOTADB -> Corruption;
// IOERR/FULL/CANTOPEN/PERM/NOLFS/PROTOCOL -> IOError; CONSTRAINT/TOOBIG/RANGE/MISMATCH ->
// InvalidArgument; anything else (a bad statement of ours) -> Internal. `db` may be null.
Status SqliteStatus(sqlite3* db, int rc, std::string_view place);

// Runs one or more statements without results (DDL, PRAGMA, BEGIN). Errors as SqliteStatus.
Status Exec(sqlite3* db, std::string_view sql, std::string_view place);

// One prepared statement. Move-only; finalized on destruction.
class Statement {
 public:
  // Compiles the first statement of `sql`. Errors as SqliteStatus with `place`.
  static Result<Statement> Prepare(sqlite3* db, std::string_view sql, std::string_view place);
  // Takes ownership of an already prepared statement (may be null: an empty statement).
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string place);

  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  // Parameters are 1-based, as in SQLite. Text and blobs are copied (SQLITE_TRANSIENT) unless
  // the *Static variant is used, whose bytes must outlive the next Step/Reset.
  Status BindInt64(int index, std::int64_t value);
  Status BindDouble(int index, double value);
  Status BindText(int index, std::string_view value);
  Status BindBlobStatic(int index, std::string_view bytes);

  // Advances: true when a row is available, false when done. Errors as SqliteStatus.
  Result<bool> Step();
  // Steps to completion, ignoring rows. Errors as SqliteStatus.
  Status Run();
  // Makes the statement ready to run again; bindings are kept.
  void Reset();

  // Columns are 0-based. Valid only after Step() returned true.
  std::int64_t ColumnInt64(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  // The bytes stay valid until the next Step/Reset of this statement.
  std::string_view ColumnBlob(int column) const;
  bool ColumnIsNull(int column) const;

  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string place_;
};

// BEGIN [IMMEDIATE] ... COMMIT. A write transaction takes the write lock up front (IMMEDIATE),
// so it waits for other writers within the busy timeout instead of failing at its first write;
// a read transaction (DEFERRED) pins one snapshot for all statements it contains (WAL).
// A read transaction begun inside an open transaction does nothing (the snapshot is already
// pinned). Destroying an uncommitted Transaction rolls back; rollback errors are ignored (SQLite
// has then already rolled back).
class Transaction {
 public:
  enum class Kind { kRead, kWrite };
  static Result<Transaction> Begin(sqlite3* db, Kind kind, std::string_view place);

  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  // Commits. After an error the transaction is rolled back by the destructor.
  Status Commit();

 private:
  Transaction(sqlite3* db, std::string place) : db_(db), place_(std::move(place)) {}
  sqlite3* db_ = nullptr;  // null once committed or moved from
  std::string place_;
};

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_STATEMENT_H_
