// File: cli/pair_comparison.h
//
// One query against one stored motion, as the browser view and `mocapdb render` show it: the
// score with its alignment path and the measure's local matrix (engine/local_matrix.h), with
// query frames numbered in the query clip's own frames (a --frames cut starting at frame F has
// its first prepared frame shown as F).
#ifndef MOCAPDB_CLI_PAIR_COMPARISON_H_
#define MOCAPDB_CLI_PAIR_COMPARISON_H_

#include <cstdint>

#include "engine/local_matrix.h"
#include "engine/partial.h"
#include "search/search_session.h"

namespace mocapdb::cli {

struct PairComparison {
  engine::MatchScore score;    // path in (query clip frame, match frame) pairs
  engine::LocalMatrix matrix;  // row_frames in query clip frames
  int first_frame = 0;         // the clip frame the prepared query starts at
  int query_frames = 0;        // frames of the prepared query (after any cut)
  int match_frames = 0;
};

// Compares prepared `query` (its frame 0 is the clip's frame `first_frame`) with stored motion
// `match` by `measure`, the best segment when `partial` is not null; the matrix pooled to at most
// `max_cells` per side. SearchSession::Compare's errors.
Result<PairComparison> ComparePair(search::SearchSession& session, const engine::Prepared& query,
                                   int first_frame, int64_t match, engine::Measure measure,
                                   const engine::PartialOptions* partial, int max_cells);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_PAIR_COMPARISON_H_
