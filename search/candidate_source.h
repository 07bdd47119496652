// File: search/candidate_source.h
//
// A candidate source: one way of choosing, among the motions that passed a query's metadata
// filter, the few that the exact rerank scores (DESIGN.md, Search). The search session holds
// four, each with its own state, and picks one per query in one place
// (SearchSession::SourceFor):
//   SummaryIndex          "coarse index"               whole-motion A-LTK and DTW (summary_index.h)
//   WindowIndexSource     "window index"               partial A-LTK and DTW (window_source.h)
//   BandedAmssEstimate    "banded AMSS estimate"       whole-motion AMSS (amss_estimate.h)
//   SubsequenceAmssEstimate "subsequence AMSS estimate" partial AMSS (amss_estimate.h)
// A small filter result, `exact`, or a query no source serves scores every passing motion.
//
// Thread safety: a source belongs to one session and is not thread-safe; Choose may use threads
// internally.
#ifndef MOCAPDB_SEARCH_CANDIDATE_SOURCE_H_
#define MOCAPDB_SEARCH_CANDIDATE_SOURCE_H_

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "engine/coarse_index.h"
#include "engine/prepare.h"
#include "model/status.h"
#include "search/query.h"

namespace mocapdb::search {

// The motions of one joint layout (values per pose row): only these are compared with a query
// of that layout.
struct Layout {
  int pose_dims = 0;                           // values per pose row (3 x joints + extensions)
  std::vector<int64_t> ids;                    // with a stored row, ascending
  const engine::CoarseIndex* index = nullptr;  // over their summaries (summary_index.h)
  bool main = false;                           // the layout with the most motions
};

// What a source is asked for one query.
struct CandidateRequest {
  const engine::Prepared* query = nullptr;
  const QueryOptions* options = nullptr;
  const Layout* layout = nullptr;                // the query's layout
  const std::vector<int64_t>* passed = nullptr;  // passed the filter: of the layout, query left out
  bool filtered = false;                         // a --where filter was given
  int64_t exclude_id = 0;                        // the query's own motion (0 = none)
  int want = 0;                                  // how many candidates, >= 1
};

struct Candidates {
  std::vector<int64_t> ids;  // at most `want` of the passed motions, in no promised order
  // Partial queries: passed motions left out because they are shorter than the query (the
  // rerank would skip them); counted in SearchResult::skipped_short.
  int shorter_left_out = 0;
  // True when the source could not narrow the pool (ids = every passed motion): the result then
  // names no coarse filter.
  bool all_passed = false;
};

class CandidateSource {
 public:
  virtual ~CandidateSource() = default;
  // What SearchResult::coarse_filter says when this source chose the candidates.
  virtual std::string_view name() const = 0;
  // How many candidates a top-k query takes when QueryOptions::candidates is 0, for a layout of
  // `layout_motions` motions.
  virtual int DefaultCount(int k, size_t layout_motions) const = 0;
  // The candidates for `request`. Errors: Corruption naming a motion with a damaged row; storage
  // errors.
  virtual Result<Candidates> Choose(const CandidateRequest& request) = 0;
};

// Documented thresholds of the pipeline (their figures: search/README.md).
inline constexpr int kAllMotionsFloor = 64;  // filters leaving <= max(4k, 64): rerank all
inline constexpr int kAllMotionsPerK = 4;
inline constexpr int kCandidatesFloor = 100;  // default candidates: see DefaultCandidates
inline constexpr int kCandidatesPerK = 10;
inline constexpr double kCandidatesPerSqrtMotion = 2.5;

// The candidates a whole-motion top-k query takes from the coarse index when
// QueryOptions::candidates is 0: max(100, 10 k, ceil(2.5 sqrt(motions of the query's layout))).
// The square-root term grows the pool with the archive, so the rerank cost grows with the square
// root of the archive.
int DefaultCandidates(int k, size_t layout_motions);
// Partial A-LTK and DTW queries (window index): twice DefaultCandidates (a segment's window
// distance predicts its alignment score less well than a summary predicts a whole motion's).
int DefaultPartialCandidates(int k, size_t layout_motions);
// Whole-motion AMSS queries (banded AMSS estimate): twice DefaultCandidates.
int DefaultAmssCandidates(int k, size_t layout_motions);
// Partial AMSS queries (subsequence AMSS estimate): twice DefaultCandidates.
int DefaultPartialAmssCandidates(int k, size_t layout_motions);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_CANDIDATE_SOURCE_H_
