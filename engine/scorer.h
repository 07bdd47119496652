// File: engine/scorer.h
//
// One entry point over the three measures: ScoreOptions bundles each scorer's options, and
// ScoreSequences dispatches on Measure (engine/score.h). ParseMeasure reads the names used on the
// command line and in SQL ("altk", "dtw", "amss").
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(Measure measure, ParseMeasure(flag_value));
//   MatchScore s = ScoreSequences(measure, query, candidate, ScoreOptions{});
#ifndef MOCAPDB_ENGINE_SCORER_H_
#define MOCAPDB_ENGINE_SCORER_H_

#include <string_view>

#include "engine/altk.h"
#include "engine/amss.h"
#include "engine/dtw.h"
#include "engine/feature_sequence.h"
#include "engine/score.h"
#include "model/status.h"

namespace mocapdb::engine {

struct ScoreOptions {
  AltkOptions altk;  // used for Measure::kAltk
  DtwOptions dtw;    // used for Measure::kDtw
  AmssOptions amss;  // used for Measure::kAmss
  // When true, the path is returned whatever the per-measure want_path says. Default off.
  bool want_path = false;
};

// Scores a against b with `measure` and its options from `options` (see AltkScore, DtwScore,
// AmssScore for results, edge cases and cost). For A-LTK pass the keypoint features, for DTW and
// AMSS the poses (engine::Prepared). An unknown enum value gives a default MatchScore (score 0).
// noexcept; thread-safe.
MatchScore ScoreSequences(Measure measure, const SequenceView& a, const SequenceView& b,
                          const ScoreOptions& options) noexcept;

// "altk" -> kAltk, "dtw" -> kDtw, "amss" -> kAmss (exact, lower case). Anything else:
// InvalidArgument "measure: unknown measure \"x\"; choose altk, dtw or amss". Thread-safe.
Result<Measure> ParseMeasure(std::string_view name);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_SCORER_H_
