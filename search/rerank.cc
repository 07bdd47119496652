// The exact rerank and top k: see rerank.h.
#include "search/rerank.h"

#include <algorithm>
#include <string>

#include "engine/batch.h"
#include "engine/parallel.h"
#include "engine/partial.h"

namespace mocapdb::search {
namespace {

Status Cancelled() { return Status::Cancelled("query", "cancelled"); }

}  // namespace

Result<Reranked> RerankTopK(const engine::Prepared& query, const std::vector<int64_t>& candidates,
                            const std::vector<std::shared_ptr<const engine::Prepared>>& sequences,
                            const QueryOptions& options) {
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
