// File: engine/amss.h
//
// AMSS, the angular metric for shape similarity (Nakamura, Taki, Nomiya, Seki, Uehara, Pattern
// Analysis and Applications 2013, doi 10.1007/s10044-011-0262-6; DESIGN.md "The method"). A series
// of N rows becomes its N' = N-1 differences q_k = v_{k+1} - v_k; two differences score
// s(q, c) = cos of their angle when it is at most 90 degrees, else 0 (a zero difference scores 0).
// Two step patterns:
// - kSlopeLimited, the published one (1-based, A(0,0) = 0, every other border cell unreachable):
//     A(i,j) = max(A(i-1,j-1) + 2s(q_i,c_j),
//                  A(i-2,j-1) + 2s(q_{i-1},c_j) + s(q_i,c_j),
//                  A(i-1,j-2) + 2s(q_i,c_{j-1}) + s(q_i,c_j)),
//   score = A(N',M') / (N' + M') in [0, 1]. Every path has weight N' + M', so this is a mean.
//   The end is reachable only when N' <= 2 M' and M' <= 2 N'.
// - kUnconstrained: S(i,j) = s(q_i,c_j) + max(S(i-1,j), S(i-1,j-1), S(i,j-1)) from (1,1) to
//   (N',M'), score = S / path_cells, in [0, 1].
// Default: kUnconstrained, because the Bandai Namco clips run from 60 to 600 frames, so many pairs
// differ by more than 2x in length and the slope-limited form cannot compare them at all.
#ifndef MOCAPDB_ENGINE_AMSS_H_
#define MOCAPDB_ENGINE_AMSS_H_

#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

// Persistent: stored in archive configurations, never renumber.
enum class AmssForm : int { kSlopeLimited = 0, kUnconstrained = 1 };

struct AmssOptions {
  // Step pattern; default kUnconstrained (see the file comment for why).
  AmssForm form = AmssForm::kUnconstrained;
  // Fill MatchScore::path. Cost: n*m bytes. Default off.
  bool want_path = false;
};

// Returns the AMSS similarity: raw_score = the DP value at the end (A or S), score as above,
// path_cells = the difference pairs on the best path (a (2,1) or (1,2) step covers two cells).
// The path lists (a.frames[i], b.frames[j]) where difference i of a is v_{i+1} - v_i and is
// reported at the frame it starts from, a.frames[i] (so the last frame never appears).
// Ties: diagonal step first; then (i-1, j) / the (2,1) step; then (i, j-1) / the (1,2) step.
// Edge cases (not errors): a sequence with fewer than 2 rows has no differences -> score = 0,
// raw_score = 0, path_cells = 0. kSlopeLimited with lengths beyond the 2x slope limit is
// unreachable -> the same zero result; path_cells == 0 is the flag.
// Invariance: scaling an input by a positive factor leaves the result unchanged (up to rounding).
// Cost: O(nm D) time; O((n + m) D) floats and n*m bytes of step codes (per-thread scratch reused
// across calls; kSlopeLimited: O(m) more, and its step codes only with the path).
// REQUIRES equal dims (MOCAPDB_DCHECK). Thread-safe: no shared state.
MatchScore AmssScore(const SequenceView& a, const SequenceView& b,
                     const AmssOptions& options) noexcept;

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_AMSS_H_
