// File: sql/internal/function_context.h
//
// The per-connection state behind sql/sqlite_functions.h: the calling connection, the search
// session opened on its main file (reopened when the archive changed), and argument readers that
// turn bad SQL values into messages naming the function and the value. Private to sql/.
#ifndef MOCAPDB_SQL_INTERNAL_FUNCTION_CONTEXT_H_
#define MOCAPDB_SQL_INTERNAL_FUNCTION_CONTEXT_H_

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "engine/partial.h"
#include "engine/score.h"
#include "model/status.h"
#include "search/search_session.h"

namespace mocapdb::sql::internal {

class FunctionContext {
 public:
  explicit FunctionContext(sqlite3* db) : db_(db) {}
  FunctionContext(const FunctionContext&) = delete;
  FunctionContext& operator=(const FunctionContext&) = delete;

  sqlite3* db() const { return db_; }
  // The session on the main database's file, current with its last commit. NotSupported when
  // the main database is not a file (":memory:"); the archive's and the session's Open errors.
  Result<search::SearchSession*> Session();

 private:
  sqlite3* db_;
  std::unique_ptr<search::SearchSession> session_;
  int64_t data_version_ = -1;
  int64_t total_changes_ = -1;
};

// "similarity(): argument 2 (a motion id) must be an integer, got text 'x'" and the like.
// `function` is the SQL name, `index` 0-based (messages count from 1).
Result<int64_t> IntegerArg(sqlite3_value* v, const char* function, int index, const char* what);
Result<std::string> TextArg(sqlite3_value* v, const char* function, int index, const char* what);
Result<engine::Measure> MeasureArg(sqlite3_value* v, const char* function, int index);
// 'whole' -> nullopt; 'subsequence' / 'window' -> the partial mode.
Result<std::optional<engine::PartialMode>> ModeArg(sqlite3_value* v, const char* function,
                                                   int index);
// A value as it reads in a message: NULL, 42, 1.5, text 'abc', a blob of 12 bytes.
std::string DescribeValue(sqlite3_value* v);

// Registers the `similar` and `similar_stats` eponymous virtual tables (sql/similar_table.cc)
// using `context`, which the `similar` module frees when the connection closes.
int RegisterSimilarTable(sqlite3* db, FunctionContext* context);

}  // namespace mocapdb::sql::internal

#endif  // MOCAPDB_SQL_INTERNAL_FUNCTION_CONTEXT_H_
