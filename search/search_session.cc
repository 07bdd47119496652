// The search pipeline over an archive: see search_session.h.
#include "search/search_session.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "engine/parallel.h"
#include "search/amss_estimate.h"
#include "search/rerank.h"
#include "search/sequence_store.h"
#include "search/window_source.h"

namespace mocapdb::search {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// A --where filter was given (a blank one means every motion).
bool HasFilter(const QueryOptions& options) {
  return options.where.find_first_not_of(" \t\r\n") != std::string::npos;
}

}  // namespace

SearchSession::SearchSession(Archive archive, SessionOptions options, CurrentConfig current)
    : options_(std::move(options)),
      current_(std::move(current)),
      store_(std::make_unique<SequenceStore>(std::move(archive), current_.stored.id,
                                             options_.cache_bytes)) {}
SearchSession::SearchSession(SearchSession&&) noexcept = default;
SearchSession& SearchSession::operator=(SearchSession&&) noexcept = default;
SearchSession::~SearchSession() = default;

Result<SearchSession> SearchSession::Open(Archive archive, const SessionOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(engine::ValidateCoarseIndexOptions(options.index));
  MOCAPDB_ASSIGN_OR_RETURN(CurrentConfig current,
                           EnsureCurrentConfiguration(&archive, options.writable));
  SearchSession session(std::move(archive), options, std::move(current));
  MOCAPDB_RETURN_IF_ERROR(session.OpenSources());
  return session;
}

Status SearchSession::OpenSources() {
  MOCAPDB_ASSIGN_OR_RETURN(
      summaries_, SummaryIndex::Open(&store_->archive(), current_.stored.id,
                                     current_.config.summary, options_.index, options_.writable));
  windows_ = std::make_unique<WindowIndexSource>(store_.get(), summaries_.get(), options_.windows,
                                                 options_.writable);
  sketches_ = std::make_unique<AmssSketches>(store_.get(), options_.amss_sketch_bytes);
  banded_amss_ = std::make_unique<BandedAmssEstimate>(sketches_.get());
  subsequence_amss_ = std::make_unique<SubsequenceAmssEstimate>(sketches_.get());
  return Status::Ok();
}

Status SearchSession::EnsureWindowIndex() { return windows_->Ensure(); }
const engine::WindowIndex* SearchSession::window_index() const { return windows_->index(); }
IndexSource SearchSession::window_index_source() const { return windows_->source(); }
const std::string& SearchSession::window_index_note() const { return windows_->note(); }
size_t SearchSession::amss_sketches() const { return sketches_->sketches(); }
size_t SearchSession::amss_sketch_bytes() const { return sketches_->bytes(); }
Archive& SearchSession::archive() { return store_->archive(); }
size_t SearchSession::cached_bytes() const { return store_->cached_bytes(); }
size_t SearchSession::cached_motions() const { return store_->cached_motions(); }

Result<SearchResult> SearchSession::Query(const Motion& clip, const QueryOptions& options,
                                          int64_t exclude_id) {
  const auto start = Clock::now();
  if (clip.frame_count < 2) {
    return Status::InvalidArgument(
        "query", "the query has " + std::to_string(clip.frame_count) + " frame" +
                     (clip.frame_count == 1 ? "" : "s") + ": " +
                     std::string(engine::MeasureName(options.measure)) +
                     " needs at least 2 (AMSS compares frame differences; a single pose gives "
                     "A-LTK and DTW no motion to compare)");
  }
  MOCAPDB_ASSIGN_OR_RETURN(engine::Prepared prepared, PrepareClip(clip));
  Result<SearchResult> result = Run(prepared, options, exclude_id, MsSince(start));
  if (result.ok()) {
    result->comparison = PreparationFor(clip.skeleton, current_.config.prepare).comparison;
  }
  return result;
}

Result<SearchResult> SearchSession::QueryStored(int64_t id, int first_frame, int last_frame,
                                                const QueryOptions& options) {
  const auto start = Clock::now();
  MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, store_->archive().Info(id));
  if (first_frame < 0) {
    if (info.frame_count < 2) {
      Motion stub;
      stub.frame_count = info.frame_count;
      return Query(stub, options, id);  // the frame-count error, worded once
    }
    Result<std::vector<std::shared_ptr<const engine::Prepared>>> stored = store_->Get({id});
    if (stored.ok()) {
      Result<SearchResult> result = Run(*stored->front(), options, id, MsSince(start));
      if (result.ok()) {
        // What the stored motion was compared as depends on its rig (PreparationFor).
        Result<Motion> motion = store_->archive().Load(id);
        if (!motion.ok()) return motion.status();
        result->comparison = PreparationFor(motion->skeleton, current_.config.prepare).comparison;
      }
      return result;
    }
    if (stored.status().code() != StatusCode::kInternal) return stored.status();
    // No stored row (a stale archive): prepare it now; Run then reports the staleness.
  }
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion, store_->archive().Load(id));
  if (first_frame >= 0) {
    MOCAPDB_ASSIGN_OR_RETURN(motion, SliceFrames(motion, first_frame, last_frame));
  }
  return Query(motion, options, id);
}

Result<SearchResult> SearchSession::QueryPrepared(const engine::Prepared& query,
                                                  const QueryOptions& options, int64_t exclude_id) {
  const int rows = static_cast<int>(query.poses.length());
  if (rows < 2) {
    return Status::InvalidArgument(
        "query", "the query has " + std::to_string(rows) + " frame" + (rows == 1 ? "" : "s") +
                     ": " + std::string(engine::MeasureName(options.measure)) +
                     " needs at least 2 (AMSS compares frame differences; a single pose gives "
                     "A-LTK and DTW no motion to compare)");
  }
  return Run(query, options, exclude_id, 0);
}

Status SearchSession::CheckCurrent() const {
  if (missing() == 0) return Status::Ok();
  const std::string path = store_->archive().path().string();
  return Status::NotSupported(
      path, std::to_string(missing()) + " of " + std::to_string(motion_count()) +
                " motions have no prepared sequences for the current configuration " +
                std::to_string(current_.stored.id) + ": run `mocapdb reindex " + path + "`");
}

Result<engine::MatchScore> SearchSession::CompareStored(int64_t a, int64_t b,
                                                        engine::Measure measure,
                                                        const engine::PartialOptions* partial) {
  MOCAPDB_ASSIGN_OR_RETURN(std::shared_ptr<const engine::Prepared> query, StoredSequences(a));
  Result<engine::MatchScore> r = Compare(*query, b, measure, partial, /*want_path=*/false);
  if (!r.ok() && r.status().IsInvalidArgument()) {
    return r.status().WithContext("motions " + std::to_string(a) + " and " + std::to_string(b));
  }
  return r;
}

Result<engine::MatchScore> SearchSession::Compare(const engine::Prepared& query, int64_t b,
                                                  engine::Measure measure,
                                                  const engine::PartialOptions* partial,
                                                  bool want_path) {
  MOCAPDB_ASSIGN_OR_RETURN(std::shared_ptr<const engine::Prepared> motion, StoredSequences(b));
  const engine::FeatureSequence& q = engine::SequenceFor(query, measure);
  const engine::FeatureSequence& m = engine::SequenceFor(*motion, measure);
  if (q.dims() != m.dims()) {
    return Status::InvalidArgument(
        "different joint layouts (" + std::to_string(query.poses.dims()) + " and " +
        std::to_string(motion->poses.dims()) +
        " values per pose): motions of different rigs are not comparable");
  }
  engine::ScoreOptions score_options;
  score_options.want_path = want_path;
  if (partial == nullptr) return engine::ScoreSequences(measure, q, m, score_options);
  return engine::PartialMatch(measure, q, m, *partial, score_options);
}

Result<engine::Prepared> SearchSession::PrepareClip(const Motion& clip) const {
  const MotionPreparation how = PreparationFor(clip.skeleton, current_.config.prepare);
  Result<engine::Prepared> prepared = engine::Prepare(clip, how.options);
  if (!prepared.ok()) return prepared.status().WithContext("query");
  return prepared;
}

Result<std::shared_ptr<const engine::Prepared>> SearchSession::StoredSequences(int64_t id) {
  MOCAPDB_RETURN_IF_ERROR(store_->archive().Info(id).status());
  MOCAPDB_RETURN_IF_ERROR(CheckCurrent());
  MOCAPDB_ASSIGN_OR_RETURN(auto sequences, store_->Get({id}));
  return sequences.front();
}

Result<const Layout*> SearchSession::LayoutOf(const engine::Prepared& query) const {
  const Layout* layout = summaries_->Find(query.poses.dims());
  if (layout != nullptr) return layout;
  // Pose rows hold 3 values per joint plus the same extension columns (root trajectory) for
  // every motion of one configuration.
  const int extra = query.poses.dims() - 3 * static_cast<int>(query.joints.size());
  return Status::InvalidArgument(
      "query", "query has " + std::to_string(query.joints.size()) +
                   " joints selected, the archive's configuration uses " +
                   std::to_string((pose_dims() - extra) / 3) +
                   (summaries_->has_other_layouts() ? " (or another rig's count)" : "") +
                   ": no stored motion has the query's joint layout; to compare across rigs, "
                   "switch the archive to the canonical configuration ('mocapdb config DB "
                   "--canonical', then 'mocapdb reindex DB')");
}

Result<std::vector<int64_t>> SearchSession::Filter(const Layout& layout,
                                                   const QueryOptions& options, int64_t exclude_id,
                                                   SearchResult* result) const {
  std::vector<int64_t> passed;
  if (HasFilter(options)) {
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<int64_t> listed, store_->archive().ListIds(options.where));
    for (int64_t id : listed) {
      const bool of_layout = layout.index->Contains(id);
      if (id != exclude_id && of_layout) passed.push_back(id);
      if (!of_layout) ++result->other_layouts;
    }
  } else {
    for (int64_t id : layout.ids) {
      if (id != exclude_id) passed.push_back(id);
    }
    result->other_layouts =
        static_cast<int>(summaries_->stored()) - static_cast<int>(layout.ids.size());
  }
  return passed;
}

CandidateSource* SearchSession::SourceFor(const engine::Prepared& query,
                                          const QueryOptions& options, const Layout& layout,
                                          size_t passed) const {
  const size_t all_limit =
      static_cast<size_t>(std::max(kAllMotionsFloor, kAllMotionsPerK * options.k));
  if (options.exact || passed <= all_limit) return nullptr;
  const bool amss = options.measure == engine::Measure::kAmss;
  if (!options.partial) {
    return amss ? static_cast<CandidateSource*>(banded_amss_.get()) : summaries_.get();
  }
  if (amss && options.partial_amss_filter == PartialAmssFilter::kSubsequenceEstimate) {
    return subsequence_amss_.get();
  }
  if (layout.main && query.poses.length() >= windows_->min_window()) return windows_.get();
  return nullptr;
}

Result<SearchResult> SearchSession::Run(const engine::Prepared& query, const QueryOptions& options,
                                        int64_t exclude_id, double prepare_ms) {
  const auto start = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double, std::milli>(prepare_ms));
  if (options.k < 1) {
    return Status::InvalidArgument("query",
                                   "k must be at least 1, got " + std::to_string(options.k));
  }
  if (options.candidates < 0) {
    return Status::InvalidArgument(
        "query", "candidates must be >= 0, got " + std::to_string(options.candidates));
  }
  MOCAPDB_RETURN_IF_ERROR(CheckCurrent());
  MOCAPDB_ASSIGN_OR_RETURN(const Layout* layout, LayoutOf(query));
  SearchResult result;
  result.query_frames = query.poses.source_frames;
  result.timing.prepare_ms = prepare_ms;

  // 1. The metadata filter.
  auto t = Clock::now();
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<int64_t> passed,
                           Filter(*layout, options, exclude_id, &result));
  result.passed_filter = static_cast<int>(passed.size());
  result.timing.filter_ms = MsSince(t);

  // 2. The candidates: from the source that serves this query, else every passing motion.
  t = Clock::now();
  Candidates candidates;
  CandidateSource* source = SourceFor(query, options, *layout, passed.size());
  if (source == nullptr) {
    candidates.ids = std::move(passed);
  } else {
    CandidateRequest request;
    request.query = &query;
    request.options = &options;
    request.layout = layout;
    request.passed = &passed;
    request.filtered = HasFilter(options);
    request.exclude_id = exclude_id;
    request.want = options.candidates > 0 ? options.candidates
                                          : source->DefaultCount(options.k, layout->ids.size());
    MOCAPDB_ASSIGN_OR_RETURN(candidates, source->Choose(request));
    if (!candidates.all_passed) result.coarse_filter = std::string(source->name());
  }
  result.timing.coarse_ms = MsSince(t);

  // 3. The exact rerank and top k.
  t = Clock::now();
  // Only the sequence the measure compares (A-LTK: the features, read and cached without poses).
  MOCAPDB_ASSIGN_OR_RETURN(auto sequences,
                           store_->Get(candidates.ids, engine::PartsFor(options.measure)));
  MOCAPDB_ASSIGN_OR_RETURN(Reranked ranked, RerankTopK(query, candidates.ids, sequences, options));
  result.candidates = ranked.scored;
  result.skipped_short = ranked.skipped_short + candidates.shorter_left_out;
  for (auto& [id, score] : ranked.top) {
    MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, store_->archive().Info(id));
    SearchHit hit;
    hit.motion_id = id;
    hit.name = std::move(info.name);
    hit.labels = std::move(info.labels);
    hit.score = std::move(score);
    result.hits.push_back(std::move(hit));
  }
  result.timing.rerank_ms = MsSince(t);
  result.timing.total_ms = MsSince(start);
  return result;
}

Result<ReindexReport> SearchSession::Reindex(const ReindexOptions& options) {
  const auto start = Clock::now();
  if (!options_.writable) {
    return Status::NotSupported(store_->archive().path().string(),
                                "reindex needs a writable archive");
  }
  const int64_t config_id = current_.stored.id;
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> missing,
                           store_->archive().MissingPreparations(config_id));
  ReindexReport report;
  report.motions = motion_count();
  report.up_to_date = motion_count() - static_cast<int64_t>(missing.size());
  const size_t batch = static_cast<size_t>(std::max(1, options.batch));
  for (size_t begin = 0; begin < missing.size(); begin += batch) {
    const size_t end = std::min(missing.size(), begin + batch);
    std::vector<Result<Motion>> motions;
    for (size_t i = begin; i < end; ++i) motions.push_back(store_->archive().Load(missing[i]));
    std::vector<Result<PreparedForStorage>> prepared(motions.size(), Status::Internal("reindex"));
    engine::ParallelFor(motions.size(), options.threads, [&](size_t i) {
      if (!motions[i].ok()) {
        prepared[i] = motions[i].status();
        return;
      }
      prepared[i] = PrepareForStorage(*motions[i], current_.config, config_id);
    });
    std::vector<StoredPreparation> rows;
    for (size_t i = 0; i < prepared.size(); ++i) {
      const int64_t id = missing[begin + i];
      if (!prepared[i].ok()) {
        const std::string name = motions[i].ok() ? " (" + motions[i]->name + ")" : "";
        report.failures.push_back("motion " + std::to_string(id) + name + ": " +
                                  std::string(prepared[i].status().message()));
        continue;
      }
      prepared[i]->row.motion_id = id;
      rows.push_back(std::move(prepared[i]->row));
    }
    MOCAPDB_RETURN_IF_ERROR(store_->archive().PutPreparations(rows));
    report.prepared += static_cast<int64_t>(rows.size());
    if (options.progress) options.progress(static_cast<int64_t>(end), missing.size());
  }
  store_->Clear();
  MOCAPDB_RETURN_IF_ERROR(OpenSources());
  report.index_points = summaries_->index().size();
  MOCAPDB_RETURN_IF_ERROR(EnsureWindowIndex());
  report.window_points = windows_->index() != nullptr ? windows_->index()->windows() : 0;
  report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace mocapdb::search
