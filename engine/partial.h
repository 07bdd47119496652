// File: engine/partial.h
//
// Partial matching (the paper's section 3.2; DESIGN.md "Partial matching"): the best segment of
// a longer `motion` that matches the whole `query`, reported with its frame range.
// - kSlidingWindow (the paper's): windows of the query's frame length, in original frames of the
//   motion, start every `slide` frames, plus one window ending at the motion's last frame; each
//   is scored whole with the measure (ScoreSequences) and the best score wins (the earliest on
//   ties). One full alignment per window.
// - kSubsequence: open-begin/open-end alignment, free start and end in the motion, the path
//   covering every query row. DTW minimises the summed distance (one O(nm) pass; the classic
//   subsequence DTW), then reports score = -(raw / path_cells). For A-LTK and AMSS the per-cell
//   normalisation makes "maximise the raw sum" favour long paths and "maximise the mean" favour
//   tiny ones, so the criterion is: the path must cover the whole query (every query row), and
//   among those the one with the highest mean local similarity per cell wins; this ratio is
//   maximised exactly by Dinkelbach's parametric method: each iteration is one O(nm) DP pass
//   maximising sum(s - lambda) with lambda the mean of the previous pass's path; lambda rises
//   monotonically and the loop stops when it no longer does (3 to 6 passes in practice, at most
//   kMaxDinkelbachPasses). Local similarities are A-LTK's cosines and AMSS's clamped cosines of
//   differences (AMSS uses the unconstrained step pattern here whatever AmssOptions::form says).
//   The score is that mean, on the same scale as AltkScore / AmssScore whole-motion scores.
#ifndef MOCAPDB_ENGINE_PARTIAL_H_
#define MOCAPDB_ENGINE_PARTIAL_H_

#include "engine/feature_sequence.h"
#include "engine/score.h"
#include "engine/scorer.h"
#include "model/status.h"

namespace mocapdb::engine {

enum class PartialMode : int { kSlidingWindow = 0, kSubsequence = 1 };  // persistent

inline constexpr int kMaxDinkelbachPasses = 20;

struct PartialOptions {
  // Default kSubsequence: one alignment instead of one per window (bench: scorers_bench).
  PartialMode mode = PartialMode::kSubsequence;
  // Sliding window only: frames between window starts (paper: s = 20). REQUIRES > 0.
  int slide = 20;
};

// Returns the best segment of `motion` for `query`: score, raw_score and path_cells as the
// measure defines them (see the file comment for the subsequence criterion), start_frame and
// end_frame in original frames of `motion`, inclusive, and the path (query frame, motion frame)
// when score_options asks for it. For AMSS, a segment of differences j0..j1 covers motion frames
// motion.frames[j0] .. motion.frames[j1 + 1].
// Frame lengths are source_frames (or frames.back() + 1 when source_frames is 0).
// Errors (InvalidArgument, place "partial matching"): an empty query or motion; slide <= 0 with
// kSlidingWindow; a query longer than the motion: "query has 300 frames, motion has 200: partial
// matching needs a motion at least as long".
// Cost: sliding window O(W n L D) for W windows of L rows; subsequence O(nm D) once plus
// O(nm) per Dinkelbach pass, with n*m floats of cost matrix and n*m bytes of steps.
// Thread-safe: no shared state.
Result<MatchScore> PartialMatch(Measure measure, const FeatureSequence& query,
                                const FeatureSequence& motion, const PartialOptions& options,
                                const ScoreOptions& score_options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PARTIAL_H_
