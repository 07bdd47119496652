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
#include <utility>
#include <vector>

#include "model/status.h"
#include "storage/internal/statement.h"

namespace mocapdb::storage::internal {

// The fields of the view, in column order, as (expression over `motions AS m`, column name)
// pairs; both backends' filters use them. The label columns are named by
// storage::LabelColumnNames (storage/backend.h).
inline constexpr std::pair<std::string_view, std::string_view> kFilterFieldColumns[] = {
    {"m.id", "id"},
    {"m.name", "name"},
    {"m.source", "source"},
    {"m.format", "format"},
    {"m.frame_count", "frames"},
    {"m.frame_rate_hz", "fps"},
    {"m.duration_s", "duration"},
    {"m.joint_count", "joints"},
    {"m.imported_at", "imported_at"},
};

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
