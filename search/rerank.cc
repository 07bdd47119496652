// The exact rerank and top k: see rerank.h.
#include "search/rerank.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "engine/batch.h"
#include "engine/dtw_lower_bounds.h"
#include "engine/parallel.h"
#include "engine/partial.h"
#include "engine/similarity_bounds.h"

namespace mocapdb::search {
namespace {

Status Cancelled() { return Status::Cancelled("query", "cancelled"); }

// Candidates scored between two looks at the k-th best score (and the cancel hook): small
// enough that a tightening k-th prunes soon, large enough to keep the cores busy. A constant,
// so the pruned and abandoned counts do not depend on the thread count.
constexpr size_t kPruneBatch = 32;

// The relative slack DtwKnn leaves on the DTW tests (dtw_lower_bounds.cc): float rounding.
constexpr double kDtwSlack = 1e-4;

// Whole motions with bounds (rerank.h): scores[i] is exact where have[i]; the others are
// proven out of the top k. Counts go to out.pruned and out.abandoned.
Status ScorePruned(const engine::FeatureSequence& q, const std::vector<int64_t>& candidates,
                   const std::vector<std::shared_ptr<const engine::Prepared>>& sequences,
                   const QueryOptions& options, const engine::ScoreOptions& score_options,
                   std::vector<engine::MatchScore>& scores, std::vector<char>& have,
                   Reranked& out) {
  const size_t count = candidates.size();
  const size_t k = static_cast<size_t>(options.k);
  const bool dtw = options.measure == engine::Measure::kDtw;
  engine::DtwOptions dtw_options = score_options.dtw;
  dtw_options.want_path = dtw_options.want_path || score_options.want_path;
  const engine::DtwQueryBounds dtw_bounds(q, dtw_options.band);
  const engine::SimilarityBounds similarity_bounds(options.measure, q, score_options.amss.form);
  // bound[i] >= candidate i's score.
  std::vector<double> bound(count);
  engine::ParallelFor(count, options.threads, [&](size_t i) {
    const engine::FeatureSequence& m = engine::SequenceFor(*sequences[i], options.measure);
    bound[i] = dtw ? -dtw_bounds.LowerBound(m) : similarity_bounds.UpperBound(m);
  });
  std::vector<size_t> order(count);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return bound[a] > bound[b]; });
  // The k best (score, id) so far, best first: the k-th is the pruning threshold.
  std::vector<std::pair<double, int64_t>> best;
  auto better = [](const std::pair<double, int64_t>& x, const std::pair<double, int64_t>& y) {
    return x.first != y.first ? x.first > y.first : x.second < y.second;
  };
  std::vector<char> abandoned(count, 0);
  size_t next = 0;
  while (next < count) {
    if (options.cancelled && options.cancelled()) return Cancelled();
    const bool full = best.size() >= k;
    const double kth = full ? best[k - 1].first : -std::numeric_limits<double>::infinity();
    // DTW: -kth is the k-th best mean distance; a candidate is out when its mean is above.
    const double distance_limit = -kth * (1 + kDtwSlack) + 1e-12;
    auto out_by_bound = [&](size_t i) {
      if (!full) return false;
      return dtw ? -bound[i] > distance_limit : bound[i] < kth - engine::kSimilarityBoundSlack;
    };
    size_t end = std::min(count, next + std::max(kPruneBatch, k - std::min(k, best.size())));
    bool stop = false;
    for (size_t p = next; p < end; ++p) {
      if (out_by_bound(order[p])) {  // and so is every later one: bounds descend
        end = p;
        stop = true;
        break;
      }
    }
    engine::ParallelFor(end - next, options.threads, [&](size_t offset) {
      const size_t i = order[next + offset];
      const engine::FeatureSequence& m = engine::SequenceFor(*sequences[i], options.measure);
      if (dtw && full) {
        bool gave_up = false;
        scores[i] = engine::DtwScoreAbandoning(q, m, dtw_options, distance_limit, &gave_up);
        abandoned[i] = gave_up ? 1 : 0;
      } else {
        scores[i] = engine::ScoreSequences(options.measure, q, m, score_options);
      }
      have[i] = abandoned[i] ? 0 : 1;
    });
    for (size_t p = next; p < end; ++p) {
      const size_t i = order[p];
      if (!have[i]) {
        ++out.abandoned;
        continue;
      }
      const std::pair<double, int64_t> entry(scores[i].score, candidates[i]);
      if (best.size() >= k && !better(entry, best.back())) continue;
      best.insert(std::upper_bound(best.begin(), best.end(), entry, better), entry);
      if (best.size() > k) best.pop_back();
    }
    next = end;
    if (stop) break;
  }
  out.pruned = static_cast<int>(count - next);
  return Status::Ok();
}

}  // namespace

Result<Reranked> RerankTopK(const engine::Prepared& query, const std::vector<int64_t>& candidates,
                            const std::vector<std::shared_ptr<const engine::Prepared>>& sequences,
                            const QueryOptions& options, Pruning pruning) {
  Reranked out;
  const engine::FeatureSequence& q = engine::SequenceFor(query, options.measure);
  engine::ScoreOptions score_options;
  score_options.want_path = options.want_path;
  std::vector<engine::MatchScore> scores;
  std::vector<char> scored(candidates.size(), 1);
  // Without a cancel hook every candidate is one batch; with one, batches short enough that a
  // cancel is answered within tens of milliseconds (a partial match costs far more per
  // candidate than a whole one).
  const size_t chunk = !options.cancelled ? std::max<size_t>(1, candidates.size())
                       : options.partial  ? 32
                                          : 512;
  if (options.partial) {
    scores.resize(candidates.size());
    const int query_frames = q.source_frames > 0 ? q.source_frames : q.frames.back() + 1;
    std::vector<Status> errors(candidates.size());
    for (size_t begin = 0; begin < candidates.size(); begin += chunk) {
      if (options.cancelled && options.cancelled()) return Cancelled();
      const size_t end = std::min(candidates.size(), begin + chunk);
      engine::ParallelFor(end - begin, options.threads, [&](size_t offset) {
        const size_t i = begin + offset;
        const engine::FeatureSequence& m = engine::SequenceFor(*sequences[i], options.measure);
        const int frames = m.source_frames > 0 ? m.source_frames : m.frames.back() + 1;
        if (frames < query_frames || m.empty()) {
          scored[i] = 0;
          return;
        }
        Result<engine::MatchScore> r =
            engine::PartialMatch(options.measure, q, m, options.partial_options, score_options);
        if (r.ok()) {
          scores[i] = std::move(r).value();
        } else {
          errors[i] = r.status();
          scored[i] = 0;
        }
      });
    }
    for (const Status& s : errors) {
      if (!s.ok() && !s.IsInvalidArgument()) return s;
    }
    for (size_t i = 0; i < errors.size(); ++i) {
      if (!errors[i].ok()) return errors[i].WithContext("motion " + std::to_string(candidates[i]));
    }
    for (char s : scored) out.skipped_short += s ? 0 : 1;
  } else if (pruning == Pruning::kBounds && options.measure != engine::Measure::kAmss &&
             options.k > 0 && candidates.size() > static_cast<size_t>(options.k)) {
    // AMSS is not pruned: its cap bound pruned no Bandai pair and costs a fifth of a pair
    // (bench/search/rerank_bench, docs/speed.md).
    scores.resize(candidates.size());
    std::fill(scored.begin(), scored.end(), 0);
    MOCAPDB_RETURN_IF_ERROR(
        ScorePruned(q, candidates, sequences, options, score_options, scores, scored, out));
  } else {
    scores.reserve(candidates.size());
    for (size_t begin = 0; begin < candidates.size(); begin += chunk) {
      if (options.cancelled && options.cancelled()) return Cancelled();
      const size_t end = std::min(candidates.size(), begin + chunk);
      std::vector<const engine::FeatureSequence*> ptrs;
      ptrs.reserve(end - begin);
      for (size_t i = begin; i < end; ++i) {
        ptrs.push_back(&engine::SequenceFor(*sequences[i], options.measure));
      }
      std::vector<engine::MatchScore> part =
          engine::ScoreBatch(options.measure, q, ptrs, score_options, options.threads);
      for (engine::MatchScore& score : part) scores.push_back(std::move(score));
    }
  }
  out.scored = static_cast<int>(candidates.size()) - out.skipped_short;
  std::vector<size_t> order;
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (scored[i]) order.push_back(i);
  }
  const size_t top = std::min(order.size(), static_cast<size_t>(options.k));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(top), order.end(),
                    [&](size_t a, size_t b) {
                      if (scores[a].score != scores[b].score) {
                        return scores[a].score > scores[b].score;
                      }
                      return candidates[a] < candidates[b];
                    });
  order.resize(top);
  for (size_t i : order) out.top.emplace_back(candidates[i], std::move(scores[i]));
  return out;
}

}  // namespace mocapdb::search
