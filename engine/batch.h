// File: engine/batch.h
//
// Scores one query against many candidates in parallel (oneTBB, in a task arena of the asked
// size). Each candidate is scored by ScoreSequences alone into its own slot, so the results are
// bitwise identical to the serial loop, in candidate order, whatever the thread count.
#ifndef MOCAPDB_ENGINE_BATCH_H_
#define MOCAPDB_ENGINE_BATCH_H_

#include <vector>

#include "engine/feature_sequence.h"
#include "engine/score.h"
#include "engine/scorer.h"

namespace mocapdb::engine {

// Returns ScoreSequences(measure, query, *candidates[i], options) for every i, in order. A null
// candidate gives a default MatchScore (score 0, path_cells 0). threads: 0 = all cores,
// 1 = the calling thread only (no TBB), n = at most n threads. Cost: the sum of the pairs' costs
// divided by the threads used. Thread-safe; callable from several threads at once.
std::vector<MatchScore> ScoreBatch(Measure measure, const FeatureSequence& query,
                                   const std::vector<const FeatureSequence*>& candidates,
                                   const ScoreOptions& options, int threads);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_BATCH_H_
