// File: engine/dtw.h
//
// Dynamic time warping of two feature sequences (DESIGN.md "The method"): Euclidean distance
// between frames, steps (i-1, j), (i, j-1), (i-1, j-1), an optional Sakoe-Chiba band. The local
// distances come a block of rows at a time from one Eigen product (internal/local_cost.h); the
// DP keeps two rows. Lower bounds and early abandoning for k-NN are in dtw_lower_bounds.h.
//
// Usage:
//   MatchScore s = DtwScore(prepared_a.poses, prepared_b.poses, DtwOptions{.band = 30});
//   // s.score = -(mean distance per path cell): 0 for identical, larger = more similar.
#ifndef MOCAPDB_ENGINE_DTW_H_
#define MOCAPDB_ENGINE_DTW_H_

#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

struct DtwOptions {
  // Sakoe-Chiba half-width in rows: cell (i, j) is allowed when |i - j| <= w, with
  // w = max(band, |n - m|) so that the end stays reachable for unequal lengths (the band is
  // widened, never made unreachable). -1 (default) = no band. Cost: O(n w) cells instead of
  // O(nm) in the DP (the local distances are still computed for whole rows).
  int band = -1;
  // Fill MatchScore::path. Cost: n*m bytes. Default off.
  bool want_path = false;
};

// The band half-width actually used for lengths n and m: -1 (none) or max(band, |n - m|).
int EffectiveDtwBand(int band, int n, int m);

// Returns raw_score = the summed frame distance on the best (least total) path from (0, 0) to
// (n-1, m-1), path_cells = its cells, score = -(raw_score / path_cells): 0 for identical
// sequences, larger = more similar. Ties between equal predecessors: diagonal first, then
// (i-1, j), then (i, j-1). Path as (a.frames[i], b.frames[j]) pairs from the first frames on.
// Edge cases: either sequence empty -> no alignment: raw_score = +inf, score = -inf,
// path_cells = 0. band >= max(n, m) is the same as no band.
// Cost: O(nm D) time for the distances, O(nm) DP steps (O(nw) with a band); O((n + m) D)
// floats and n*m bytes of step codes, in per-thread scratch reused across calls. REQUIRES equal
// dims (MOCAPDB_DCHECK). Thread-safe: no shared state.
MatchScore DtwScore(const SequenceView& a, const SequenceView& b,
                    const DtwOptions& options) noexcept;

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_DTW_H_
