// File: search/sharded_search.h
//
// A query on a sharded archive (storage/shard_set.h; docs/scale.md "Shards"): the query's
// prepared sequences are made once (a stored motion's row read from its shard, or a clip or a
// stored motion's frames prepared here with the shards' configuration), sent to every shard's
// similar(bytea, ...) (the extension, sql/postgres/) at once, and each shard's top k is merged
// by score (ties by name, then shard) into the top k of the whole archive.
//
// What equals the single-server answer: with QueryOptions::exact, the ranks, names and scores of
// one server holding every motion (each score depends on the pair only, and the union of the
// shards' top k holds the global top k). Without it each shard narrows its own candidates (its
// coarse index or estimate over its motions, and a shard whose filter passes at most max(4k, 64)
// motions reranks them all), so a hit can differ from the single server's where that one's
// coarse filter missed a motion a shard reranked, or the reverse: the recall of each shard's
// source is at least the single server's (fewer motions per index), not the same set.
//
// Thread safety: none needed (no state); the shards compute in parallel.
#ifndef MOCAPDB_SEARCH_SHARDED_SEARCH_H_
#define MOCAPDB_SEARCH_SHARDED_SEARCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "model/motion.h"
#include "model/status.h"
#include "search/query.h"
#include "storage/shard_set.h"

namespace mocapdb::search {

// The query: a stored motion (shard, id; frames [first_frame, last_frame] or, first_frame < 0,
// the whole motion, left out of the results), or a clip (a file's motion, already cut).
struct ShardedQuery {
  int shard = -1;
  int64_t id = 0;
  int first_frame = -1;
  int last_frame = -1;
  const Motion* clip = nullptr;  // when set, shard and id are unused
};

struct ShardedHit {
  int shard = 0;          // index in the shard list
  int64_t motion_id = 0;  // the id on that shard
  std::string name;
  double score = 0;
  double raw_score = 0;
  int start_frame = -1;  // partial queries; -1 otherwise
  int end_frame = -1;
  std::string path;  // the alignment path as JSON ([[query frame, motion frame], ...]) if asked
};

// What one shard did.
struct ShardReport {
  std::string location;  // as listed
  bool answered = false;
  std::string error;  // when not answered
  int passed_filter = 0;
  int scored = 0;
  int skipped_short = 0;
  int other_layouts = 0;
  std::string coarse_filter;  // empty: every passing motion reranked
  int64_t bytes_sent = 0;
  int64_t bytes_received = 0;
  double ms = 0;
};

struct ShardedResult {
  std::vector<ShardedHit> hits;  // best first, at most k
  std::vector<ShardReport> shards;
  bool partial = false;  // some shard did not answer (only with allow_partial)
  std::string query_name;
  int query_frames = 0;     // frames of the query motion (or of its cut)
  int64_t query_bytes = 0;  // the prepared query sent to each shard
};

// Runs `query` on every shard of `set`. Errors: the query shard's (InvalidArgument "--shard 5:
// the list has 3 shards"; NotFound "<shard>: motion 99"; NotSupported "... run `mocapdb reindex`"
// when its row is missing); a shard that does not answer: its IOError naming it (its host and
// port), unless allow_partial, when the others' answer is marked partial (still an error when no
// shard answers); a shard's statement error naming it (a shard whose extension lacks
// similar(bytea): "... CREATE EXTENSION mocapdb / ALTER EXTENSION mocapdb UPDATE"); a shard with
// another configuration (InvalidArgument from its similar()). Cost: the query's preparation, one
// round trip to every shard in parallel, a merge of shards x k rows.
Result<ShardedResult> QuerySharded(const storage::ShardSet& set, const ShardedQuery& query,
                                   const QueryOptions& options, bool allow_partial);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_SHARDED_SEARCH_H_
