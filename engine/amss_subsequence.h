// File: engine/amss_subsequence.h
//
// The coarse filter of partial AMSS queries: a cheap estimate of PartialMatch's subsequence AMSS
// score (partial.h: the path covers every query difference, starts and ends anywhere in the
// motion, and maximises the mean clamped cosine per cell, by Dinkelbach's method) computed on
// the 8-dimensional sketches of amss_band.h (unit frame differences projected on the archive's
// principal axes and normalised again) instead of the full differences, with at most a few
// Dinkelbach passes. Why not the window index (window_index.h) as for A-LTK and DTW: pose
// windows find the planted segment first but do not predict AMSS ranks 2-10 (engine/README.md,
// Decisions). The estimate keeps AMSS's own criterion; what it drops is precision
// in the cosines (8 of the pose's 69 dimensions) and, with few passes, the last steps of the
// ratio's convergence (the estimate is a lower bound of the sketch optimum: the mean of a real
// path).
// The defaults (one pass from lambda 0.8, stride 1) and their measured recall and cost against
// the exact scan: engine/README.md, Decisions (bench/search/growing_archive_bench.cc, partial run).
// Stateless; every function is pure and thread-safe.
//
// Usage:
//   const AmssSketchMatrix q = AmssSketch(query.poses, axes), c = AmssSketch(motion.poses, axes);
//   double estimate = AmssSubsequenceEstimate(q, c, {});
#ifndef MOCAPDB_ENGINE_AMSS_SUBSEQUENCE_H_
#define MOCAPDB_ENGINE_AMSS_SUBSEQUENCE_H_

#include <Eigen/Core>

#include "engine/amss_band.h"

namespace mocapdb::engine {

struct AmssSubsequenceOptions {
  // Dinkelbach passes at most, >= 1 (clamped). Each costs one O(nm) DP over the n x m cells;
  // the loop also stops when the mean no longer rises. PartialMatch runs up to
  // kMaxDinkelbachPasses (3 to 6 in practice). Default 1, with initial_lambda 0.8
  // (engine/README.md, Decisions).
  int passes = 1;
  // The first pass's lambda (the offset subtracted from every cell). Negative: the least cell
  // (as PartialMatch: the first pass maximises the plain sum, a path over most of a long
  // motion, whose mean is far below the best segment's, so it needs several passes). Any start
  // works (Dinkelbach climbs from the first path's mean); one at or above the scores of good
  // matches makes one pass enough: the first path is then the best short segment. Default 0.8
  // (engine/README.md, Decisions).
  double initial_lambda = 0.8;
  // Time thinning, >= 1 (clamped): each run of `stride` consecutive rows of both inputs is
  // summed and normalised again (the mean direction over `stride` frame differences) before the
  // alignment, so the cells drop by stride^2. Default 1: stride 2 lost recall (engine/README.md,
  // Decisions).
  int stride = 1;
};

// The subsequence AMSS criterion of PartialMatch on direction rows: cells s(i, j) = cosine of
// query row i and motion row j clamped to [0, 1], the path from row 0 to row n-1 of `query` with
// free start and end columns in `motion`, steps (i-1, j-1), (i-1, j), (i, j-1) (ties diagonal
// first), maximising the mean cell; returns that mean after at most options.passes passes, in
// [0, 1]. With the full unit differences (AmssSketch with identity axes) and enough passes it is
// PartialMatch's AMSS score (up to rounding). Edge cases (not errors): 0 when either has no rows;
// a query with more rows than the motion still has paths (steps (i-1, j)): no length check here,
// callers skip motions shorter than the query as PartialMatch does. With stride s > 1 the
// rows are thinned first (ceil(rows / s) rows each, the last run possibly shorter). REQUIRES
// equal columns
// (checked). Cost: O(nm r) for the cosines plus O(nm) per pass; n*m floats of cells and (up to
// 4 MiB) n*m bytes of step codes, per-thread scratch reused.
double AmssSubsequenceEstimate(const Eigen::Ref<const AmssSketchMatrix>& query,
                               const Eigen::Ref<const AmssSketchMatrix>& motion,
                               const AmssSubsequenceOptions& options) noexcept;

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_AMSS_SUBSEQUENCE_H_
