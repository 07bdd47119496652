// File: storage/internal/motion_filter.h
//
// Private to storage/: compiles the user's --where expression of Archive::List into a statement
// that yields motion ids. The expression runs over a CTE named motion_fields with one column per
// motion field (id, name, source, format, frames, fps, duration, joints, imported_at) and one
// TEXT column per label key (a correlated lookup in labels' primary key, so a motion without the
// label gives NULL). The user text is compiled under an authorizer that permits only SELECT,
// READ, FUNCTION and RECURSIVE (so no writes, PRAGMAs, ATTACH or DDL can even compile), the
// statement must be read-only, and nothing may follow it. Not thread-safe (uses the connection).
#ifndef MOCAPDB_STORAGE_INTERNAL_MOTION_FILTER_H_
#define MOCAPDB_STORAGE_INTERNAL_MOTION_FILTER_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"
#include "storage/internal/statement.h"

namespace mocapdb::storage::internal {

// The view's column name for each label key in `keys` (sorted, distinct): the key itself, or
// "label_<key>" when it equals a field name or an earlier column case-insensitively (SQLite
// identifiers ignore ASCII case), with "_2", "_3", ... appended while still taken. Pure.
std::vector<std::string> LabelColumnNames(const std::vector<std::string>& keys);

// Prepares "SELECT id FROM motion_fields WHERE (<where_sql>) ORDER BY id" (plain
// "SELECT id FROM motions ORDER BY id" when where_sql is blank). Errors: InvalidArgument
// "--where: <sqlite3_errmsg>" when it does not compile or is refused by the authorizer,
// InvalidArgument "--where: only one statement is allowed" when text follows a ';'. Removes any
// authorizer installed on `db`. REQUIRES: called inside a read transaction so that the label
// keys read here match what the statement will see.
Result<Statement> CompileMotionFilter(sqlite3* db, std::string_view where_sql,
                                      std::string_view place);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_MOTION_FILTER_H_
