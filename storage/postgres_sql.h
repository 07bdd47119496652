// File: storage/postgres_sql.h
//
// A user's SQL text on a PostgreSQL archive's own connection: what `mocapdb sql` (cli/) and
// Archive.sql() (python/) run, one implementation for both. The text is sent as one simple
// query, so the server runs its statements in one implicit transaction (all or nothing) unless
// the text controls its own, and returns one result per statement. Unqualified names find the
// archive's tables (schema mocapdb) first, then the user's (public). Without `write` the text
// runs with default_transaction_read_only on (a write fails with SQLSTATE 25006); the
// connection's search_path and read-only setting are restored afterwards, so the archive's
// later calls see the connection as before.
//
// Values arrive in text format and become cells the way SQLite would type them: int2/int4/int8
// integers, float4/float8/numeric reals, bool 1 or 0, bytea a blob, NULL null, every other type
// (text, varchar, json, timestamps, arrays, ...) its text.
//
// Errors (Status "place: statement N: <server's primary message>"):
//   IOError "<archive>: ..." for a lost connection (SQLSTATE class 08), Busy "<archive>: ..." for
//   serialization failures, deadlocks and lock timeouts, Cancelled "sql: cancelled" when
//   `cancelled` said stop (the server's statement is cancelled with PQcancel), InvalidArgument
//   "sql: statement N: ..." for anything else (a syntax error, a missing table, a write without
//   `write`, to which read_only_hint is appended). A text that leaves a transaction open is
//   rolled back: InvalidArgument "sql: the statements left a transaction open (rolled back):
//   end it with COMMIT". After any error nothing of the text was committed, unless the text
//   itself committed part of it.
// Thread safety: uses the archive's connection; the caller serialises it with every other use
// of the archive (Archive is not thread-safe). Cost: the server's; the whole result is read.
#ifndef MOCAPDB_STORAGE_POSTGRES_SQL_H_
#define MOCAPDB_STORAGE_POSTGRES_SQL_H_

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb {

// One value of a result row.
struct SqlCell {
  enum class Type { kNull, kInteger, kReal, kText, kBlob };
  Type type = Type::kNull;
  int64_t integer = 0;
  double real = 0;
  std::string text;  // text (UTF-8 as the server sends it), or the bytes of a blob
};

// The rows of one statement that returns columns.
struct SqlResultSet {
  std::vector<std::string> columns;
  std::vector<std::vector<SqlCell>> rows;
};

struct SqlScriptOutput {
  std::vector<SqlResultSet> sets;  // one per statement that returned rows, in order
  int64_t changes = 0;             // rows changed by the statements without rows
};

struct PostgresSqlOptions {
  // Let the text change the archive. Default false: read-only.
  bool write = false;
  // Appended to the message of a write refused for read-only ("(pass --write ...)").
  std::string read_only_hint;
  // Asked every 20 ms while the server works (on the calling thread): true cancels the
  // statement on the server and returns Cancelled "sql: cancelled". Null = never.
  std::function<bool()> cancelled;
};

// Runs `sql` on `archive` (REQUIRES a PostgreSQL archive: archive.postgres_handle() not null;
// InvalidArgument otherwise). The contract is the file comment's.
Result<SqlScriptOutput> RunPostgresSql(const Archive& archive, std::string_view location,
                                       std::string_view sql, const PostgresSqlOptions& options);

}  // namespace mocapdb

#endif  // MOCAPDB_STORAGE_POSTGRES_SQL_H_
