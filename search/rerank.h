// File: search/rerank.h
//
// The exact rerank of a query's candidates and the top k: candidates scored on all cores with
// the query's measure (engine::ScoreSequences for whole motions, engine::PartialMatch for the
// best segment of each), best first by score, ties by motion id. Stateless; thread-safe.
//
// Whole-motion pruning (Pruning::kBounds, the default; DTW and A-LTK): every candidate first gets
// a cheap bound of its score (DTW: LB_Kim / LB_Keogh, engine/dtw_lower_bounds.h; A-LTK: the cap
// bound of engine/similarity_bounds.h, proved there). AMSS candidates are all scored: the same
// cap bound on its differences is sound but too loose to pay (docs/speed.md). Candidates are then
// scored in that order, best bound first, in batches; once k are scored, a candidate whose bound is
// below the k-th best score so far (minus a rounding slack) cannot enter the top k, and neither can
// any after it, so the rerank stops; DTW candidates are scored with early abandoning at the k-th
// best mean distance. Pruned and abandoned candidates score strictly below the final k-th, so the
// top k, its order and its scores are exactly those of scoring every candidate (Pruning::kNone).
#ifndef MOCAPDB_SEARCH_RERANK_H_
#define MOCAPDB_SEARCH_RERANK_H_

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "engine/prepare.h"
#include "engine/score.h"
#include "model/status.h"
#include "search/query.h"

namespace mocapdb::search {

struct Reranked {
  std::vector<std::pair<int64_t, engine::MatchScore>> top;  // at most options.k, best first
  int scored = 0;         // candidates ranked: scored exactly, or proven out of the top k (below)
  int pruned = 0;         // whole motions: proven out by their bound alone, never scored
  int abandoned = 0;      // whole motions, DTW: scoring stopped early, proven out of the top k
  int skipped_short = 0;  // partial: candidates shorter than the query (or empty), not scored
};

enum class Pruning { kBounds, kNone };

// Scores `candidates` (with their decoded `sequences`, parallel to them) against `query` as
// `options` says (measure, partial, want_path, threads) and keeps the best options.k.
// Errors: PartialMatch's errors other than InvalidArgument as they are; an InvalidArgument of one
// candidate with context "motion 12"; Cancelled "query: cancelled" when options.cancelled says
// so between batches. `pruning` applies to whole motions (the file comment); partial matches
// score every candidate. Cost: at most one pair score per candidate plus one bound each.
Result<Reranked> RerankTopK(const engine::Prepared& query, const std::vector<int64_t>& candidates,
                            const std::vector<std::shared_ptr<const engine::Prepared>>& sequences,
                            const QueryOptions& options, Pruning pruning = Pruning::kBounds);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_RERANK_H_
