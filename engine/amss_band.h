// File: engine/amss_band.h
//
// The coarse filter of AMSS queries: a cheap estimate of the unconstrained AMSS score (amss.h)
// to rank every candidate before the exact score reranks the best of them. Why not the summary
// vectors: AMSS compares frame-to-frame difference directions along its best path, and with the
// default preparation most of a difference's length sits in the three root-velocity columns,
// whose frame-to-frame changes are dominated by capture jitter; no summary of poses or of
// difference directions (PAA, moments, landmarks) predicted its top 10 (engine/README.md,
// Decisions). Two
// approximations that keep its per-frame differences:
//   - AmssSketch: the unit differences projected on a few principal axes of the archive's
//     frame differences and normalised again (the cosines of the projected directions);
//   - AmssBandEstimate: the AMSS DP restricted to a band around the line from the first cell to
//     the last (|j - i (m-1)/(n-1)| <= half width), each cell's cosine computed only there.
// The search uses 8 axes and a band of 0.1 x the longer length; their measured recall and cost
// are in engine/README.md, Decisions (bench/search/amss_coarse_bench.cc).
// Stateless; every function is pure and thread-safe.
//
// Usage:
//   const FeatureMatrix axes = AmssSketchAxes(sample_differences, kAmssSketchDims);
//   const AmssSketchMatrix qa = AmssSketch(query.poses, axes), qb = AmssSketch(motion.poses, axes);
//   double estimate = AmssBandEstimate(qa, qb, {});
#ifndef MOCAPDB_ENGINE_AMSS_BAND_H_
#define MOCAPDB_ENGINE_AMSS_BAND_H_

#include <Eigen/Core>

#include "engine/feature_sequence.h"

namespace mocapdb::engine {

// Rows: one unit direction per frame difference (a zero difference stays a zero row).
using AmssSketchMatrix = FeatureMatrix;

// The sketch width the search uses (principal axes kept); AmssBandEstimate has a compiled
// fast path for it.
inline constexpr int kAmssSketchDims = 8;

struct AmssBandOptions {
  // Half width of the band as a fraction of the longer sequence's differences, > 0. Default
  // 0.1: narrower lost recall, wider gained little for more cells (engine/README.md,
  // Decisions). Cost: about 2 x fraction of the exact DP's cells (more for very unequal
  // lengths).
  double fraction = 0.1;
  // Lower bound of the half width, in cells (short sequences keep some freedom). Default 4.
  int min_half_width = 4;
};

// The principal axes (columns, `count` of them, by decreasing variance) of the uncentred
// second moment of `differences` (rows: frame differences of sample motions), as the
// projection of AmssSketch. count is clamped to [1, differences.cols()]. A sample with no rows
// gives the first `count` coordinate axes. Cost O(rows d^2 + d^3).
FeatureMatrix AmssSketchAxes(const Eigen::Ref<const FeatureMatrix>& differences, int count);

// The frame differences of `poses` (rows v_{k+1} - v_k), the input of AmssSketchAxes. No rows
// for fewer than 2 poses.
FeatureMatrix FrameDifferences(const FeatureSequence& poses);

// The unit differences of `poses` projected on `axes` (d x r, from AmssSketchAxes) and
// normalised again: row k = P^T (v_{k+1} - v_k) / its norm, zero when that norm is 0. No rows
// for fewer than 2 poses. REQUIRES axes.rows() == poses.dims() (checked). O(n d r).
AmssSketchMatrix AmssSketch(const FeatureSequence& poses,
                            const Eigen::Ref<const FeatureMatrix>& axes);

// The unconstrained AMSS score (amss.h: cells s = max(0, cos), S(i,j) = s(i,j) + max of the
// three predecessors, ties diagonal first, then (i-1, j), then (i, j-1); score S / path cells)
// of two unit-direction matrices, over the band only: row i of `a` (n rows) may pair with the
// columns of `b` (m rows) within the half width of i (m-1)/(n-1); the half width is at least
// the slope, so the band is connected and always holds the first and the last cell. With a
// half width >= m it is the exact unconstrained AMSS of the same directions. 0 when either has
// no rows. In [0, 1] for unit rows. REQUIRES equal columns (checked). Cost O(n w r) for a half
// width w, O(m) memory.
double AmssBandEstimate(const Eigen::Ref<const AmssSketchMatrix>& a,
                        const Eigen::Ref<const AmssSketchMatrix>& b,
                        const AmssBandOptions& options) noexcept;

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_AMSS_BAND_H_
