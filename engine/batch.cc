// Batch scoring on oneTBB: see batch.h.
#include "engine/batch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace mocapdb::engine {

std::vector<MatchScore> ScoreBatch(Measure measure, const FeatureSequence& query,
                                   const std::vector<const FeatureSequence*>& candidates,
                                   const ScoreOptions& options, int threads) {
  std::vector<MatchScore> out(candidates.size());
  auto score_one = [&](size_t i) {
    if (candidates[i] != nullptr) out[i] = ScoreSequences(measure, query, *candidates[i], options);
  };
  if (threads == 1 || candidates.size() < 2) {
    for (size_t i = 0; i < candidates.size(); ++i) score_one(i);
    return out;
  }
  tbb::task_arena arena(threads <= 0 ? tbb::task_arena::automatic : threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, candidates.size(), 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i != r.end(); ++i) score_one(i);
                      });
  });
  return out;
}

}  // namespace mocapdb::engine
