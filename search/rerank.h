// File: search/rerank.h
//
// The exact rerank of a query's candidates and the top k: every candidate scored on all cores
// with the query's measure (engine::ScoreBatch for whole motions, engine::PartialMatch for the
// best segment of each), best first by score, ties by motion id. Stateless; thread-safe.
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
  int scored = 0;                                           // candidates scored
  int skipped_short = 0;  // partial: candidates shorter than the query (or empty), not scored
};

// Scores `candidates` (with their decoded `sequences`, parallel to them) against `query` as
// `options` says (measure, partial, want_path, threads) and keeps the best options.k.
// Errors: PartialMatch's errors other than InvalidArgument as they are; an InvalidArgument of one
// candidate with context "motion 12"; Cancelled "query: cancelled" when options.cancelled says
// so between batches. Cost: one pair score per candidate.
Result<Reranked> RerankTopK(const engine::Prepared& query, const std::vector<int64_t>& candidates,
                            const std::vector<std::shared_ptr<const engine::Prepared>>& sequences,
                            const QueryOptions& options);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_RERANK_H_
