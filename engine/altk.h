// File: engine/altk.h
//
// A-LTK similarity of two feature sequences (Fang, Huy, Huang, Kawagoe, Journal of Computers
// 10(1), 2015; DESIGN.md "The method"):
//   SIM(A, B) = cos(a_1, b_1) + max(SIM(A, rest B), SIM(rest A, rest B), SIM(rest A, B)),
//   SIM = 0 when either sequence is empty (the paper's "infinity for both empty" is a misprint).
// Computed as an O(nm) dynamic program over the suffixes, with the cosines taken a block of rows
// at a time as one Eigen product of row-normalised feature matrices. Because an empty rest scores
// 0, the best path starts at (a_1, b_1) and may stop before the last row or column (when all
// continuations have a negative sum).
//
// Usage:
//   MatchScore s = AltkScore(prepared_a.features, prepared_b.features, AltkOptions{});
//   // s.score in [-1, 1]: the mean cosine over the cells of the best path.
#ifndef MOCAPDB_ENGINE_ALTK_H_
#define MOCAPDB_ENGINE_ALTK_H_

#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

struct AltkOptions {
  // Fill MatchScore::path (pairs of original frames). Cost: n*m bytes of step codes. Default off.
  bool want_path = false;
};

// Returns raw_score = SIM(A, B) and score = raw_score / path_cells (the cells on the best path),
// which ranks well where the raw sum does not (the raw sum grows with length: DESIGN.md).
// Edge cases: either sequence empty -> score = raw_score = 0, path_cells = 0, empty path. A row
// of zero norm has cosine 0 with everything. Cosines are clamped to [-1, 1].
// Tie-breaking between equal continuations: rest of both (diagonal) first, then rest A (next row
// of a, same row of b), then rest B; stopping (an empty rest, value 0) counts as the diagonal.
// The path lists (a.frames[i], b.frames[j]) from (a.frames[0], b.frames[0]) onwards.
// Invariance: scaling either input by a positive factor leaves the result unchanged (up to
// rounding).
// Cost: O(nm (D + 1)) time; O((n + m) D) floats and n*m bytes of step codes, in per-thread
// scratch reused across calls (none allocated once a thread has seen a pair of that size).
// REQUIRES a.dims() == b.dims() when both are non-empty (MOCAPDB_DCHECK). noexcept apart from
// allocation failure, which terminates. Thread-safe: no shared state.
MatchScore AltkScore(const SequenceView& a, const SequenceView& b,
                     const AltkOptions& options) noexcept;

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_ALTK_H_
