// Batch scoring on oneTBB (engine/parallel.h): see batch.h.
#include "engine/batch.h"

#include "engine/parallel.h"

namespace mocapdb::engine {

std::vector<MatchScore> ScoreBatch(Measure measure, const FeatureSequence& query,
                                   const std::vector<const FeatureSequence*>& candidates,
                                   const ScoreOptions& options, int threads) {
  std::vector<MatchScore> out(candidates.size());
  auto score_one = [&](size_t i) {
    if (candidates[i] != nullptr) out[i] = ScoreSequences(measure, query, *candidates[i], options);
  };
  ParallelFor(candidates.size(), threads, score_one);
  return out;
}

}  // namespace mocapdb::engine
