// File: search/search_session.h
//
// An archive opened for search (DESIGN.md, Search; issue 4): the current configuration, the
// stored summaries and the coarse index over them, the decoded prepared sequences of the motions
// a query touched (cached), and the query pipeline
//
//   query clip -> engine::Prepare with the archive's configuration -> SQL metadata filter
//   (Archive::ListIds, the `list --where` syntax) -> if at most max(4k, 64) motions pass, all of
//   them, else the coarse index's nearest candidates among those that pass (KnnFiltered widens
//   until enough pass) -> exact rerank on all cores (engine::ScoreBatch) -> top k.
//
// Decisions:
// - Motions are compared only with motions of the same joint layout (values per pose row): a
//   rig of another joint count (or a marker set) is searchable among its own kind. The largest
//   layout's index is persisted; the others are built on open. SearchResult::other_layouts
//   counts what a query left out for that reason.
// - A query never mixes configurations: it fails (NotSupported, "run `mocapdb reindex DB`") when
//   any motion lacks the current configuration's row. Reindex() fills the gaps.
// - The small-filter threshold max(4k, 64): below it a rerank of every passing motion costs a
//   few milliseconds (bench/sql/query_bench.cc), so the coarse filter could only lose recall.
//   Default candidates max(10k, 100, 2.5 sqrt(motions)) (DefaultCandidates): recall@10 = 1.0 on
//   the Bandai archive for every measure, >= 0.96 on perturbed archives of 10k and 100k.
// - Whole-motion AMSS queries do not use the summaries either: the pose summary predicts A-LTK
//   and DTW but not AMSS (recall@10 0.50 at 250 candidates of 10,000 motions; README, Scale).
//   Instead every passing motion of the layout gets the banded AMSS estimate
//   (engine/amss_band.h: unit frame differences projected on 8 principal axes of the layout's
//   frame differences, the AMSS DP in a band of 0.1 x the longer length), and the best
//   DefaultAmssCandidates are scored exactly. The axes are fitted on the layout's first AMSS
//   query to a sample of its motions (as the window index's PCA) and the sketches are made
//   from the stored sequences when first needed, then kept for the session (nothing is stored
//   in the archive: the axes follow the archive's content, so a new session refits them).
//   Cost: about a third of the exact scan's DP cells plus the rerank.
// - Partial queries do not use the whole-motion summaries (a summary of a 1-second piece says
//   nothing about where it sits in a long motion). When more motions than the small-filter
//   threshold pass and the query has at least WindowIndexOptions::min_window rows, the window
//   index (engine/window_index.h: windows of 16..512 rows of every motion of the main layout)
//   names the candidates, and the exact partial alignment runs over those whole motions; else,
//   or with `exact`, every passing motion is scanned on all cores. The window index is made on
//   the first partial query that needs it (loaded from the archive when stored and current,
//   brought up to date with Add / Remove when motions changed, built from the stored sequences
//   otherwise) and saved when the session is writable; bench/sql/growing_archive_bench measures
//   its recall against the scan.
// - Partial AMSS queries do not use the window index (it finds the planted segment but does not
//   predict AMSS ranks 2-10: recall@10 0.18-0.35 at 1,000 long motions): when more motions than
//   the small-filter threshold pass, every passing motion of the layout gets the subsequence
//   AMSS estimate on its sketch (engine/amss_subsequence.h: PartialMatch's criterion on the
//   8-dimensional sketches above, a few Dinkelbach passes), motions with fewer sketch rows than
//   the query are left out (counted in skipped_short), and the best
//   DefaultPartialAmssCandidates are aligned exactly. QueryOptions::partial_amss_filter keeps
//   the window index available for comparison.
// - The index is persisted per configuration (Archive::SaveIndex) with the fingerprint of the
//   summaries it holds. Open compares it with CoarseIndex::FingerprintOf the stored summaries:
//   equal -> the stored trees are loaded; different (motions imported or removed since) -> the
//   stored index is brought up to date with Add / Remove (CoarseIndex rebuilds itself once grown
//   by rebuild_factor) and, if the fingerprints still differ, rebuilt; missing or corrupt (the
//   blob's own checksum fails) -> rebuilt. A writable session saves whatever it changed.
//   CoarseIndex::Deserialize checks the blob before FLANN sees a byte.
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

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "engine/amss_band.h"
#include "engine/amss_subsequence.h"
#include "engine/coarse_index.h"
#include "engine/partial.h"
#include "engine/prepare.h"
#include "engine/score.h"
#include "engine/scorer.h"
#include "engine/window_index.h"
#include "model/motion.h"
#include "model/status.h"
#include "search/configuration.h"
#include "storage/archive.h"

namespace mocapdb::search {

// Documented thresholds of the pipeline (see the file comment).
inline constexpr int kAllMotionsFloor = 64;  // filters leaving <= max(4k, 64): rerank all
inline constexpr int kAllMotionsPerK = 4;
inline constexpr int kCandidatesFloor = 100;  // default candidates: see DefaultCandidates
inline constexpr int kCandidatesPerK = 10;
inline constexpr double kCandidatesPerSqrtMotion = 2.5;

// The coarse candidates a top-k query scores when QueryOptions::candidates is 0:
// max(100, 10 k, ceil(2.5 sqrt(motions of the query's layout))). The square-root term grows the
// pool with the archive: bench/sql/growing_archive_bench's perturbed Bandai archives measured
// recall@10 0.993 / 0.997 with 100 / 200 candidates at 10,000 motions and 0.873 / 0.930 / 0.960
// with 100 / 400 / 800 at 100,000 (README, Scale), so 250 and 791 candidates there; the rerank
// cost (about 0.05-0.1 ms per candidate) grows with the square root of the archive.
int DefaultCandidates(int k, size_t layout_motions);

// The candidates a partial top-k query takes from the window index when QueryOptions::candidates
// is 0: twice DefaultCandidates. bench/sql/growing_archive_bench (1,000 long motions, 100
// planted 40-frame queries, A-LTK) measured recall@10 against the scan 0.943 / 0.981 / 0.998
// with 100 / 200 / 400 candidates (24.6 / 48.9 / 117 ms against the scan's 203 ms); DTW 0.990 /
// 0.996 / 1.000. A segment's window distance predicts its alignment score less well than a
// whole motion's summary predicts its score, hence the larger pool.
int DefaultPartialCandidates(int k, size_t layout_motions);

// The candidates a whole-motion AMSS top-k query reranks exactly when QueryOptions::candidates
// is 0: twice DefaultCandidates, chosen by the banded AMSS estimate (engine/amss_band.h) over
// every motion that passes the filter. bench/sql/amss_coarse_bench.cc (10,000 perturbed Bandai
// copies, 30 queries) measured its recall@10 0.947 / 0.970 / 0.983 with 250 / 500 / 1,000
// candidates (the pose summary: 0.497 / 0.610 / 0.713).
int DefaultAmssCandidates(int k, size_t layout_motions);

// The candidates a partial AMSS top-k query reranks exactly when QueryOptions::candidates is 0,
// chosen by the subsequence AMSS estimate (engine/amss_subsequence.h) over every motion that
// passes the filter: twice DefaultCandidates. bench/sql/growing_archive_bench (long motions,
// planted 40-frame queries, recall@10 against the scan) measured 0.989 with these 200 at 1,000
// motions (100: 0.979) and 0.996 with these 274 at 3,000 (100: 0.992); the window index 0.333
// and 0.212.
int DefaultPartialAmssCandidates(int k, size_t layout_motions);

struct SessionOptions {
  // The coarse index's search parameters (not part of the configuration). Defaults measured in
  // bench/engine/coarse_index_bench.cc and bench/sql/query_bench.cc: 4 trees, 128 checks.
  engine::CoarseIndexOptions index;
  // The window index of partial queries (its `index` field: the search parameters of its trees).
  engine::WindowIndexOptions windows;
  // Open a writable archive: a missing current configuration is set to the default and a
  // rebuilt or updated index is saved. false: nothing is written.
  bool writable = true;
  // Decoded sequences kept between queries (least recently used dropped first), so that repeated
  // queries do not decode the same rows again while memory stays bounded on a large archive
  // (about 90 KB per Bandai motion: the default holds about 10,000). 0 = keep none.
  size_t cache_bytes = size_t{1} << 30;
  // AMSS sketches (engine/amss_band.h, about 6 KB per Bandai motion, 48 KB per long motion of
  // 1,500 frames) kept between AMSS queries. Beyond it the sketches a query lacks are made for
  // that query and dropped, so memory stays bounded on a large archive at the price of decoding
  // those motions again. Default 512 MiB (about 90,000 Bandai motions). 0 = keep none.
  size_t amss_sketch_bytes = size_t{512} << 20;
};

// How the index got into memory on Open (or after Reindex).
enum class IndexSource { kLoaded, kUpdated, kRebuilt };
const char* IndexSourceName(IndexSource source);  // "loaded", "updated", "rebuilt"

// The coarse filter of partial AMSS queries (QueryOptions::partial_amss_filter).
enum class PartialAmssFilter {
  kSubsequenceEstimate,  // engine/amss_subsequence.h over every passing motion (the default)
  kWindowIndex,          // the window index of A-LTK and DTW (kept for comparison: low recall)
};

struct QueryOptions {
  engine::Measure measure = engine::Measure::kAltk;
  int k = 10;            // results, >= 1
  std::string where;     // SQL filter as for `list --where`; blank = every motion
  bool partial = false;  // best segment of each motion (motions shorter than the query skip)
  engine::PartialOptions partial_options;  // mode (default subsequence) and slide
  int candidates = 0;                      // coarse candidates; 0 = DefaultCandidates; >= 0
  bool exact = false;      // skip the coarse filter: rerank every motion passing the filter
  bool want_path = false;  // alignment paths in the hits
  int threads = 0;         // 0 = all cores
  // Partial AMSS queries on large filter results only: which coarse filter names the candidates
  // (see the file comment) and the estimate's Dinkelbach passes.
  PartialAmssFilter partial_amss_filter = PartialAmssFilter::kSubsequenceEstimate;
  engine::AmssSubsequenceOptions partial_amss;
};

struct SearchHit {
  int64_t motion_id = 0;
  std::string name;
  Labels labels;
  engine::MatchScore score;  // start_frame / end_frame set for partial matches
};

struct QueryTiming {
  double prepare_ms = 0;  // preparing the query clip
  double filter_ms = 0;   // the SQL metadata filter
  double coarse_ms = 0;   // the coarse index
  double rerank_ms = 0;   // loading candidates' sequences and exact scoring
  double total_ms = 0;
};

struct SearchResult {
  std::vector<SearchHit> hits;  // best first (score descending, ties by id), at most k
  int passed_filter = 0;        // motions passing --where (the query motion excluded)
  int candidates = 0;           // motions scored exactly
  int skipped_short = 0;        // partial: motions shorter than the query
  // Motions not compared because their joint layout (values per pose row: another rig, another
  // joint count) differs from the query's. Counted among those passing the filter when one is
  // given, else among all.
  int other_layouts = 0;
  // How the query was compared: "canonical" (on the canonical joints, across rigs), "rig-only"
  // (its own rig's joints), with ", no root trajectory" for rigs without a hip or shoulder pair
  // (search/configuration.h PreparationFor).
  std::string comparison;
  // Which: "coarse index" (the summaries' FLANN index), "window index" (partial A-LTK / DTW),
  // "banded AMSS estimate" (whole-motion AMSS) or "subsequence AMSS estimate" (partial AMSS);
  // empty when every passing motion was scored.
  std::string coarse_filter;
  // A coarse filter chose the candidates (coarse_filter names it).
  bool coarse_used() const { return !coarse_filter.empty(); }
  int query_frames = 0;  // frames of the prepared query
  QueryTiming timing;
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
  // loads every stored summary of it and gets the coarse index as the file comment says.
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
  // `exclude_id` (0 = none) is left out of the results. Cost: see the file comment.
  Result<SearchResult> Query(const Motion& clip, const QueryOptions& options,
                             int64_t exclude_id = 0);
  // Searches with stored motion `id`, excluded from its own results. first_frame < 0: the whole
  // motion, using its stored sequences (bit-identical to what it is compared with); else frames
  // [first_frame, last_frame] of the stored motion, prepared now. NotFound "<path>: motion 99".
  Result<SearchResult> QueryStored(int64_t id, int first_frame, int last_frame,
                                   const QueryOptions& options);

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

  // Makes the window index of partial queries current (see the file comment: load, update or
  // build from the stored sequences, then save when writable). Partial queries call it when they
  // need it; `reindex` calls it so that the first partial query does not pay for the build.
  // Errors: Corruption for a damaged prepared row; storage errors on save.
  Status EnsureWindowIndex();
  // The window index, or null before EnsureWindowIndex (or when no motion is stored).
  const engine::WindowIndex* window_index() const { return windows_.get(); }
  IndexSource window_index_source() const { return window_source_; }
  // Why the window index was updated or built ("no stored window index", "fingerprint differs:
  // 3 added, 0 removed, 1 changed"); empty when loaded as stored.
  const std::string& window_index_note() const { return window_note_; }

  // Motions with an AMSS sketch kept (see the file comment) and the bytes those take.
  // AMSS sketches kept for the next queries, and their bytes (at most
  // SessionOptions::amss_sketch_bytes).
  size_t amss_sketches() const { return amss_sketches_.size(); }
  size_t amss_sketch_bytes() const { return amss_sketch_bytes_; }

  // Motions without the current configuration's row (0 = ready to query).
  int64_t missing() const { return missing_; }
  int64_t motion_count() const { return motion_count_; }
  // The current configuration as the archive stores it: its row (id, key text, created_at).
  const Configuration& stored_configuration() const { return current_.stored; }
  // What the current configuration asks for: the preparation and summary options that rows of
  // stored_configuration().id were made with and a query is prepared with.
  const SearchConfig& search_config() const { return current_.config; }
  // Coordinates per pose of the stored sequences (3 x joints); 0 when nothing is stored.
  int pose_dims() const { return pose_dims_; }
  const engine::CoarseIndex& index() const { return *index_; }
  IndexSource index_source() const { return index_source_; }
  // Why the index was updated or rebuilt ("no stored index", "stored index is corrupt: ...",
  // "fingerprint differs: 2 added, 1 removed"); empty when loaded as stored.
  const std::string& index_note() const { return index_note_; }
  Archive& archive() { return archive_; }
  // What the decoded-sequence cache holds now (see SessionOptions::cache_bytes).
  size_t cached_bytes() const { return cache_total_; }
  size_t cached_motions() const { return cache_.size(); }

 private:
  SearchSession(Archive archive, SessionOptions options, CurrentConfig current);
  Status LoadIndex();
  Status SaveIndex();
  // Builds windows_ from every main-layout motion's stored sequences, streamed in chunks.
  Status BuildWindowIndex();
  using DecodedRows = std::vector<std::pair<int64_t, engine::Prepared>>;
  // Decodes the stored rows of `ids` (no cache; ids without a row left out), or hands them to
  // `each` kWindowChunk at a time (DecodeChunks: a chunk per call; DecodeInChunks: a motion per
  // call). Corruption naming a motion.
  Result<DecodedRows> DecodeStored(const std::vector<int64_t>& ids) const;
  Status DecodeChunks(const std::vector<int64_t>& ids,
                      const std::function<Status(const DecodedRows&)>& each) const;
  Status DecodeInChunks(const std::vector<int64_t>& ids,
                        const std::function<Status(int64_t, const engine::Prepared&)>& each) const;
  // A PCA sample: the rows `rows_of` gives (`dims` columns) for motions spread evenly over `ids`
  // (kWindowSampleMotions of them), thinned evenly to at most kWindowSampleRows rows.
  Result<engine::FeatureMatrix> SampleRows(
      const std::vector<int64_t>& ids, int dims,
      const std::function<engine::FeatureMatrix(const engine::Prepared&)>& rows_of) const;
  // The SummaryHash of main-layout motion `id` (binary search of ids_), or null when absent.
  const uint64_t* SummaryHashOf(int64_t id) const;
  // EnsureWindowIndex with only scale `scale` (-1: all) loaded when the stored index is current.
  Status EnsureWindowIndex(int scale);
  // Loads scale `scale` (-1: every scale) of windows_ from the archive. Corruption when a part
  // is missing, damaged or of another save than the header.
  Status LoadWindowScales(int scale);
  // NotSupported "... run `mocapdb reindex`" when motions lack the current configuration's row.
  Status CheckCurrent() const;
  // The `want` motions of `pool` (all of one layout, `layout_ids`) with the best banded AMSS
  // estimate for `query`, best first, ties by id; makes the layout's sketch axes and the pool's
  // missing sketches first. With `partial` the estimate is the subsequence one
  // (engine/amss_subsequence.h) and motions with fewer sketch rows than the query are left out
  // and counted in *shorter_left_out. Corruption naming a motion with a damaged row.
  Result<std::vector<int64_t>> AmssCandidates(const engine::Prepared& query,
                                              const std::vector<int64_t>& pool,
                                              const std::vector<int64_t>& layout_ids, int want,
                                              int threads,
                                              const engine::AmssSubsequenceOptions* partial,
                                              int* shorter_left_out);
  Result<SearchResult> Run(const engine::Prepared& query, const QueryOptions& options,
                           int64_t exclude_id, double prepare_ms);
  // Decoded sequences of `ids` (from the cache, loading the others). Corruption naming a motion.
  Result<std::vector<std::shared_ptr<const engine::Prepared>>> Sequences(
      const std::vector<int64_t>& ids);

  Archive archive_;
  SessionOptions options_;
  CurrentConfig current_;
  // The main layout (the most motions): ids with a stored row, ascending, and the persisted
  // index over their summaries.
  std::vector<int64_t> ids_;
  std::unique_ptr<engine::CoarseIndex> index_;
  // SummaryHash of each main-layout motion's summary, parallel to ids_ (the window index's
  // content hashes), and the window index once a partial query needed it.
  std::vector<uint64_t> summary_hashes_;
  std::unique_ptr<engine::WindowIndex> windows_;
  IndexSource window_source_ = IndexSource::kRebuilt;
  std::string window_note_;
  uint64_t window_stored_fingerprint_ = 0;  // of the stored parts windows_ was loaded from
  // Motions of other layouts (another rig, another joint count), by values per pose row: each
  // with an index built on open (not persisted; they are usually few).
  struct Layout {
    std::vector<int64_t> ids;
    std::shared_ptr<engine::CoarseIndex> index;
  };
  std::map<int, Layout> other_layouts_;
  IndexSource index_source_ = IndexSource::kRebuilt;
  std::string index_note_;
  int pose_dims_ = 0;
  int64_t missing_ = 0;
  int64_t motion_count_ = 0;
  struct CacheEntry {
    std::shared_ptr<const engine::Prepared> prepared;
    size_t bytes = 0;
    uint64_t last_use = 0;  // cache_tick_ of the last Sequences call that used it
  };
  std::unordered_map<int64_t, CacheEntry> cache_;
  // AMSS coarse filter: principal axes of the frame differences per layout (values per pose
  // row), fitted to a sample of that layout's motions on its first AMSS query, and each
  // motion's sketch once a query needed it (kept apart from the sequence cache: about 6 KB a
  // motion, and a query reads every passing motion's sketch).
  std::map<int, engine::FeatureMatrix> amss_axes_;
  std::unordered_map<int64_t, std::shared_ptr<const engine::AmssSketchMatrix>> amss_sketches_;
  size_t amss_sketch_bytes_ = 0;
  size_t cache_total_ = 0;
  uint64_t cache_tick_ = 0;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_SEARCH_SESSION_H_
