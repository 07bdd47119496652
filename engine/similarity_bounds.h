// File: engine/similarity_bounds.h
//
// Upper bounds on the A-LTK and AMSS scores (engine/altk.h, engine/amss.h) of one query against
// many candidates, cheap enough to run before the scorers so that a k-NN rerank can skip the
// candidates whose bound cannot reach the current k-th best score (search/rerank.h).
//
// Why the bound holds. Both measures score a pair by a mean over the cells of one alignment path
// of a cell similarity c(i, j) <= 1: A-LTK the cosine of the row-normalised features, AMSS
// s = max(0, cosine) of the normalised row differences (the slope-limited form a weighted mean
// with weights summing to N' + M'). So score <= max over the path's cells <= max_i U_i, where
// U_i >= c(i, j) for every j. U_i comes from a spherical cap holding the candidate's unit rows:
// with centre u (the normalised sum of the unit rows) and radius t = the largest angle from u
// to a unit row, any unit row y of the candidate is within angle t of u, so by the triangle
// inequality on the sphere the angle between a query row x and y is at least a(x, u) - t and
// cos(x, y) <= cos(max(0, a(x, u) - t)). The same with the roles swapped bounds the columns;
// the score bound is the smaller of the two. Rows of zero norm have similarity 0 with
// everything, and every bound is floored at 0 (sound: a cell's value may be 0; a bound of 0 only
// prunes when the k-th best score is positive).
// The unconstrained AMSS form is tighter: its path runs from the first to the last cell, so it
// visits every query row (k_i >= 1 cells in row i) and has L <= N' + M' - 1 cells; then
//   score <= (sum_i k_i U_i) / L <= (sum_i U_i + (L - N') U_max) / L
//          <= (sum_i U_i + (M' - 1) U_max) / (N' + M' - 1),
// the last step because (A + (L - N') U) / L = U - (N' U - A) / L grows with L (A <= N' U).
// Without trigonometry: with x = cos a(x, u) and c = cos t, the bound is 1 when x >= c, else
// cos(a - t) = x c + sqrt(1 - x^2) sqrt(1 - c^2); it grows with x and falls with c, so x is
// rounded up and c down by kCosineRounding (far above the float rounding of the dot products).
// The scorers' own cosines are float dot products of the same unit rows, so callers prune only
// below the bound minus a slack (kSimilarityBoundSlack).
// Thread safety: a SimilarityBounds is immutable after construction; UpperBound is const and
// may be called from several threads at once.
#ifndef MOCAPDB_ENGINE_SIMILARITY_BOUNDS_H_
#define MOCAPDB_ENGINE_SIMILARITY_BOUNDS_H_

#include <Eigen/Core>

#include "engine/amss.h"
#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

// The absolute slack a caller leaves between a bound and the k-th score before it prunes: far
// above the float rounding of a mean of clamped cosines (about 1e-6), far below the score gaps
// that decide ranks.
inline constexpr double kSimilarityBoundSlack = 1e-4;

class SimilarityBounds {
 public:
  // The query's unit rows and cap, once per query. `measure` is kAltk or kAmss (kDtw: every
  // bound is +inf). For kAltk pass the keypoint features, for kAmss the poses (SequenceFor).
  // Cost O(n D).
  SimilarityBounds(Measure measure, const FeatureSequence& query, AmssForm amss_form);

  // An upper bound of ScoreSequences(measure, query, candidate).score (see the file comment).
  // +inf for kDtw; exactly 0 when either side has no rows (no differences for AMSS), which is
  // the scorers' score there. Cost O((n + m) D). Thread-safe.
  double UpperBound(const FeatureSequence& candidate) const;

 private:
  struct Cap {
    Eigen::VectorXf centre;  // unit, or empty when no row is non-zero
    double cos_radius = 1;   // the cosine of the radius, rounded down
    double sin_radius = 0;
  };
  using Rows = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using RowsRef = Eigen::Ref<const Rows>;
  // One side's rows (A-LTK: the features as they are; AMSS: the normalised differences) and
  // the inverse of each row's norm (0 for a zero row).
  static Eigen::VectorXf InverseNorms(const RowsRef& rows);
  static Cap CapOf(const RowsRef& rows, const Eigen::VectorXf& inverse_norms);
  // Per row, the bound of its similarity to any row inside `cap`.
  static Eigen::VectorXd RowBounds(const RowsRef& rows, const Eigen::VectorXf& inverse_norms,
                                   const Cap& cap);
  double Aggregate(const Eigen::VectorXd& rows, int other_length) const;
  double Bound(const RowsRef& rows, const Eigen::VectorXf& inverse_norms) const;

  Measure measure_;
  AmssForm amss_form_;
  Rows query_rows_;  // n' x D: the query's side as above
  Eigen::VectorXf query_inverse_norms_;
  Cap query_cap_;
};

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_SIMILARITY_BOUNDS_H_
