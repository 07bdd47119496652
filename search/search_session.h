// File: search/search_session.h
//
// An archive opened for search (DESIGN.md, Search): the current configuration, the stored
// sequences (sequence_store.h), the candidate sources (candidate_source.h) and the query path
//
//   Query / QueryStored: the clip prepared with the archive's configuration (PrepareClip)
//   -> Run: the query's joint layout (other rigs are searched among their own kind)
//   -> Filter: the SQL metadata filter (Archive::ListIds, the `list --where` syntax)
//   -> SourceFor: the one place that picks the candidate source for the query, or none
//   -> the source's candidates (QueryOptions::candidates, else its default count)
//   -> RerankTopK (rerank.h): exact scores on all cores, top k -> hits with names and labels.
//
// Which source serves which query (SourceFor): none when `exact` or when at most
// max(4k, 64) motions pass the filter (then a rerank of all of them is cheap); else
// whole-motion A-LTK and DTW: the summaries' coarse index (summary_index.h); whole-motion AMSS:
// the banded AMSS estimate; partial AMSS: the subsequence AMSS estimate (amss_estimate.h;
// QueryOptions::partial_amss_filter keeps the window index available for comparison); partial
// A-LTK and DTW on the main layout with a query of at least WindowIndexOptions::min_window rows:
// the window index (window_source.h); other partial queries scan every passing motion. The
// measured recall of each default: search/README.md.
//
// A query never mixes configurations: it fails (NotSupported, "run `mocapdb reindex DB`") when
// any motion lacks the current configuration's row; Reindex fills the gaps.
//
// Thread safety: a SearchSession is move-only and not thread-safe (it owns an Archive, one per
// thread); queries use threads internally.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(path, {}));
//   MOCAPDB_ASSIGN_OR_RETURN(SearchSession session, SearchSession::Open(std::move(archive), {}));
//   QueryOptions q;  q.k = 5;  q.where = "style = 'sad'";
//   MOCAPDB_ASSIGN_OR_RETURN(SearchResult r, session.QueryStored(12, -1, -1, q));
#ifndef MOCAPDB_SEARCH_SEARCH_SESSION_H_
#define MOCAPDB_SEARCH_SEARCH_SESSION_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/coarse_index.h"
#include "engine/partial.h"
#include "engine/prepare.h"
#include "engine/score.h"
#include "engine/window_index.h"
#include "model/motion.h"
#include "model/status.h"
#include "search/candidate_source.h"
#include "search/configuration.h"
#include "search/query.h"
#include "search/summary_index.h"
#include "storage/archive.h"

namespace mocapdb::search {

class AmssSketches;
class BandedAmssEstimate;
class SequenceStore;
class SubsequenceAmssEstimate;
class WindowIndexSource;

struct SessionOptions {
  // The coarse index's search parameters (not part of the configuration): 4 trees, 128 checks
  // (chosen by bench/engine/coarse_index_bench.cc and bench/search/query_bench.cc).
  engine::CoarseIndexOptions index;
  // The window index of partial queries (its `index` field: the search parameters of its trees).
  engine::WindowIndexOptions windows;
  // Open a writable archive: a missing current configuration is set to the default and a
  // rebuilt or updated index is saved. false: nothing is written.
  bool writable = true;
  // Decoded sequences kept between queries (least recently used dropped first), so that repeated
  // queries do not decode the same rows again while memory stays bounded on a large archive
  // (about 90 KB per Bandai motion). 0 = keep none.
  size_t cache_bytes = size_t{1} << 30;
  // AMSS sketches (amss_estimate.h; about 6 KB per Bandai motion) kept between AMSS queries.
  // Beyond it the sketches a query lacks are made for that query and dropped, so memory stays
  // bounded on a large archive at the price of decoding those motions again. 0 = keep none.
  size_t amss_sketch_bytes = size_t{512} << 20;
};

struct ReindexOptions {
  int threads = 0;  // preparation threads; 0 = all cores
  int batch = 64;   // motions per write transaction, >= 1
  // Called after each batch with (done, total); may be empty.
  std::function<void(int64_t, int64_t)> progress;
};

struct ReindexReport {
  int64_t motions = 0;                // motions in the archive
  int64_t up_to_date = 0;             // already had the current configuration's row
  int64_t prepared = 0;               // rows written now
  std::vector<std::string> failures;  // "motion 12 (name): <why>"
  int64_t index_points = 0;
  int64_t window_points = 0;  // windows in the window index of partial queries
  double seconds = 0;
};

class SearchSession {
 public:
  // Opens `archive` for search: reads (or, writable, sets the default) current configuration,
  // loads every stored summary of it and gets the coarse index (summary_index.h).
  // Errors: EnsureCurrentConfiguration's; Corruption from a damaged summary row; the index's
  // InvalidArgument for bad SessionOptions::index. A corrupt stored index is not an error
  // (it is rebuilt; index_note() says why). Cost: O(motions x summary length) plus a load or a
  // build of the index.
  static Result<SearchSession> Open(Archive archive, const SessionOptions& options);

  SearchSession(SearchSession&&) noexcept;
  SearchSession& operator=(SearchSession&&) noexcept;
  SearchSession(const SearchSession&) = delete;
  SearchSession& operator=(const SearchSession&) = delete;
  ~SearchSession();

  // Searches with `clip` (a file's motion, already cut to its frames). Errors:
  //   InvalidArgument "query: k must be at least 1, got 0", "query: candidates must be >= 0";
  //   InvalidArgument "query: the query has 1 frame: amss needs at least 2 ..." (every measure
  //     needs 2: AMSS compares frame differences, A-LTK's and DTW's normalised scores of a
  //     single pose say nothing about motion);
  //   InvalidArgument "query: query has 31 joints selected, the archive's configuration uses 22"
  //   InvalidArgument "--where: <SQLite's text>" from the filter;
  //   NotSupported "<path>: 3 of 20 motions have no prepared sequences for the current
  //     configuration 2: run `mocapdb reindex <path>`";
  //   Prepare's errors for the clip; Corruption for a damaged stored row.
  // `exclude_id` (0 = none) is left out of the results. Cost: the filter, the chosen
  // source's cost, and one exact score per candidate.
  Result<SearchResult> Query(const Motion& clip, const QueryOptions& options,
                             int64_t exclude_id = 0);
  // Searches with stored motion `id`, excluded from its own results. first_frame < 0: the whole
  // motion, using its stored sequences (bit-identical to what it is compared with); else frames
  // [first_frame, last_frame] of the stored motion, prepared now. NotFound "<path>: motion 99".
  Result<SearchResult> QueryStored(int64_t id, int first_frame, int last_frame,
                                   const QueryOptions& options);
  // Searches with a query prepared elsewhere (engine::DecodePrepared of a stored row of this
  // configuration, or PrepareClip on another archive of the same configuration: a shard's
  // similar(bytea), issue 18), exactly as Query and QueryStored search with the same sequences.
  // `exclude_id` (0 = none) is left out of the results. Errors: Query's, with "the query has 1
  // frame" counting the prepared pose rows. Cost: as Query without the preparation.
  Result<SearchResult> QueryPrepared(const engine::Prepared& query, const QueryOptions& options,
                                     int64_t exclude_id = 0);

  // Scores stored motion `b` for stored motion `a` as a query with `a` would (a is the query,
  // b the candidate), on their stored sequences: whole motions, or the best segment of b when
  // `partial` is set. Errors: NotFound "<path>: motion 99"; the NotSupported staleness error of
  // Query; PartialMatch's InvalidArgument (b shorter than a); Corruption for a damaged row.
  // Cost: one pair (the sequences are cached).
  Result<engine::MatchScore> CompareStored(int64_t a, int64_t b, engine::Measure measure,
                                           const engine::PartialOptions* partial = nullptr);

  // Scores stored motion `b` for a prepared query (PrepareClip or StoredSequences), as
  // CompareStored does; `want_path` fills the alignment path. InvalidArgument when the joint
  // layouts differ; otherwise CompareStored's errors.
  Result<engine::MatchScore> Compare(const engine::Prepared& query, int64_t b,
                                     engine::Measure measure, const engine::PartialOptions* partial,
                                     bool want_path);

  // The preparation Query gives `clip` (PreparationFor its rig and the current configuration).
  // Prepare's errors with context "query".
  Result<engine::Prepared> PrepareClip(const Motion& clip) const;

  // Stored motion `id`'s sequences of the current configuration (through the cache).
  // NotFound "<path>: motion 99"; the NotSupported staleness error; Corruption.
  Result<std::shared_ptr<const engine::Prepared>> StoredSequences(int64_t id);

  // Prepares every motion lacking the current configuration's row (parallel, `batch` motions
  // per transaction), then rebuilds and saves the index and the window index. A motion that fails
  // to prepare is reported and skipped. NotSupported when the session is read-only.
  Result<ReindexReport> Reindex(const ReindexOptions& options);

  // Makes the window index of partial queries current (window_source.h). Partial queries call
  // it when they need it; `reindex` calls it so that the first partial query does not pay for
  // the build. Errors: Corruption for a damaged prepared row; storage errors on save.
  Status EnsureWindowIndex();
  // The window index, or null before EnsureWindowIndex (or when no motion is stored).
  const engine::WindowIndex* window_index() const;
  IndexSource window_index_source() const;
  // Why the window index was updated or built; empty when loaded as stored.
  const std::string& window_index_note() const;

  // AMSS sketches kept for the next queries, and their bytes (at most
  // SessionOptions::amss_sketch_bytes).
  size_t amss_sketches() const;
  size_t amss_sketch_bytes() const;

  // Motions without the current configuration's row (0 = ready to query).
  int64_t missing() const { return summaries_->missing(); }
  int64_t motion_count() const { return summaries_->stored() + summaries_->missing(); }
  // The current configuration as the archive stores it: its row (id, key text, created_at).
  const Configuration& stored_configuration() const { return current_.stored; }
  // What the current configuration asks for: the preparation and summary options that rows of
  // stored_configuration().id were made with and a query is prepared with.
  const SearchConfig& search_config() const { return current_.config; }
  // Coordinates per pose of the main layout's stored sequences; 0 when nothing is stored.
  int pose_dims() const { return summaries_->main().pose_dims; }
  const engine::CoarseIndex& index() const { return summaries_->index(); }
  IndexSource index_source() const { return summaries_->source(); }
  // Why the index was updated or rebuilt ("no stored index", "stored index is corrupt: ...",
  // "fingerprint differs: 2 added, 1 removed"); empty when loaded as stored.
  const std::string& index_note() const { return summaries_->note(); }
  Archive& archive();
  // What the decoded-sequence cache holds now (see SessionOptions::cache_bytes).
  size_t cached_bytes() const;
  size_t cached_motions() const;

 private:
  SearchSession(Archive archive, SessionOptions options, CurrentConfig current);
  // (Re)reads the summaries and makes every candidate source afresh.
  Status OpenSources();
  // NotSupported "... run `mocapdb reindex`" when motions lack the current configuration's row.
  Status CheckCurrent() const;
  // The layout of `query`: InvalidArgument when no stored motion has its joint layout.
  Result<const Layout*> LayoutOf(const engine::Prepared& query) const;
  // The motions of `layout` that pass options.where (the query's own left out); counts the
  // passing motions of other layouts in result->other_layouts.
  Result<std::vector<int64_t>> Filter(const Layout& layout, const QueryOptions& options,
                                      int64_t exclude_id, SearchResult* result) const;
  // The source that narrows a query's candidates (the file comment), or null: score every
  // passing motion.
  CandidateSource* SourceFor(const engine::Prepared& query, const QueryOptions& options,
                             const Layout& layout, size_t passed) const;
  Result<SearchResult> Run(const engine::Prepared& query, const QueryOptions& options,
                           int64_t exclude_id, double prepare_ms);

  SessionOptions options_;
  CurrentConfig current_;
  std::unique_ptr<SequenceStore> store_;
  std::unique_ptr<SummaryIndex> summaries_;
  std::unique_ptr<WindowIndexSource> windows_;
  std::unique_ptr<AmssSketches> sketches_;
  std::unique_ptr<BandedAmssEstimate> banded_amss_;
  std::unique_ptr<SubsequenceAmssEstimate> subsequence_amss_;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_SEARCH_SESSION_H_
