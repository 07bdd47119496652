// File: sql/sqlite_functions.h
//
// Similarity inside SQLite (issue 5): SQL functions and a table-valued function over an archive,
// registered on any connection to it, used by `mocapdb sql` and by the loadable extension
// libmocapdb_sqlite (sql/extension/), so that the stock sqlite3 shell can ask the same questions.
//
//   similarity(a_id, b_id [, measure [, mode [, slide]]])  REAL: the normalised score of stored
//       motion b for query a (larger = more similar for every measure), as `mocapdb query` ranks
//       it; mode 'whole' (default), 'subsequence' or 'window' (partial: b's best segment).
//   label(id, key)   TEXT: the motion's label value, NULL when it has no such label.
//   labels(id)       TEXT: all its labels as a JSON object ('{}' when none), NULL for no motion.
//   similar(query [, measure [, k [, mode [, slide [, filter [, candidates [, exact
//           [, with_path]]]]]]]])
//       the eponymous virtual table: the top k of `mocapdb query` for `query` (a stored motion's
//       id, a stored motion's name, or a motion file's path), through the same metadata filter
//       (`filter`, the `list --where` syntax), coarse index and exact rerank. Columns: rank,
//       motion_id, name, score, raw_score, start_frame, end_frame (partial modes; NULL for
//       whole motions), path (JSON [[query_frame, motion_frame], ...] when with_path = 1).
//       The arguments are hidden columns: `FROM similar WHERE query = 12 AND k = 5` works too;
//       they take '=' only (anything else is an error naming the column), and query is required.
//       Why fewer than k rows came back is on every row, as `mocapdb query` prints it under its
//       table: passed_filter (motions passing the filter, the query excluded), scored (motions
//       scored exactly), skipped_short (partial modes: motions shorter than the query, which
//       cannot hold it), other_layouts (motions of another joint layout, i.e. another rig: not
//       compared) and coarse_filter (the candidate source: 'coarse index', 'window index',
//       'banded AMSS estimate' or 'subsequence AMSS estimate'; NULL when every motion that
//       passed was scored).
//   similar_stats(the arguments of similar)
//       one row, also when similar() returns none: hits (the rows similar() returns for the same
//       arguments), passed_filter, scored, skipped_short, other_layouts and coarse_filter as
//       above, and comparison ('canonical' or 'rig-only', with ", no root trajectory" for rigs
//       without hips). E.g. `SELECT hits, passed_filter, skipped_short FROM similar_stats(5,
//       'dtw', 10, 'subsequence')` gives (0, 47, 47) when every other motion is shorter than
//       motion 5. It runs the query again: similar()'s cost.
//
// Decisions:
// - The search side opens its own read-only connection to the main database's file (an
//   search::SearchSession, so results equal `mocapdb query`'s), lazily on first use and again
//   whenever the archive changed (PRAGMA data_version for other connections' commits,
//   sqlite3_total_changes for this connection's). label()/labels() read the calling connection.
// - similarity() of a pair that similar() leaves out (b shorter than a in a partial mode, or of
//   another joint layout) is an SQL error that says which, not NULL: a NULL would read as a
//   missing value and vanish silently in avg(). Keep such pairs out with a WHERE on frame_count.
// - Errors are SQL errors with the function's name and the value at fault, e.g.
//   "similarity(): argument 1 (a motion id) must be an integer, got text 'x'"; NULL arguments
//   are errors too (a similarity of nothing is a mistake, not a missing value).
//
// Thread safety: the registered state belongs to one connection; SQLite serialises calls on it.
#ifndef MOCAPDB_SQL_SQLITE_FUNCTIONS_H_
#define MOCAPDB_SQL_SQLITE_FUNCTIONS_H_

#include "model/status.h"

struct sqlite3;

namespace mocapdb::sql {

// Registers the functions and the `similar` and `similar_stats` modules on `db`; their state is
// freed when `db` closes. Internal with SQLite's message when a registration fails. The archive is
// opened only when a function first needs it (errors then come back from that SQL call: not a file,
// not an archive, a stale configuration).
Status RegisterSqlFunctions(sqlite3* db);

}  // namespace mocapdb::sql

#endif  // MOCAPDB_SQL_SQLITE_FUNCTIONS_H_
