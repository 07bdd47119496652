// File: python/src/sql_runner.h
//
// Archive.sql(statement): SQL against the archive with mocapdb's SQL functions registered
// (sql/sqlite_functions.h: similarity(), label(), labels(), similar(), similar_stats()), on a
// connection of its own as `mocapdb sql` uses: read-only (PRAGMA query_only) unless `write`,
// defensive, foreign keys on. Every statement of the text runs; a write script runs as one
// transaction (all or nothing). Returns the rows of the last statement that returns columns, each
// row as (column name, value) pairs; values are NULL, int64, double, text or blob.
// Errors: InvalidInput "sql: statement 2: <SQLite's message>" (with " (read-only: pass
// write=True to change the archive)" for a write without it); Busy, Corruption, IOError by
// SQLite's code. Thread safety: one connection per call; call without the GIL.
#ifndef MOCAPDB_PYTHON_SRC_SQL_RUNNER_H_
#define MOCAPDB_PYTHON_SRC_SQL_RUNNER_H_

#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "model/status.h"

namespace mocapdb::python {

struct SqlBlob {
  std::string bytes;
};
using SqlValue = std::variant<std::monostate, int64_t, double, std::string, SqlBlob>;

struct SqlRows {
  std::vector<std::string> columns;
  std::vector<std::vector<SqlValue>> rows;
};

Result<SqlRows> RunSql(const std::string& archive_path, const std::string& sql, bool write);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_SQL_RUNNER_H_
