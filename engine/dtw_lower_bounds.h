// File: engine/dtw_lower_bounds.h
//
// Lower bounds on DTW (engine/dtw.h) and a k-nearest-neighbour scan that uses them, cascading
// from cheap to expensive: LB_Kim, then LB_Keogh, then DTW with early abandoning, then full DTW.
//
// What is bounded. DtwScore ranks by score = -(raw / path_cells), and path-length normalisation
// breaks the textbook bounds, which bound the raw sum. Every path of an n x m alignment has at
// most n + m - 1 cells, so raw / path_cells >= raw / (n + m - 1) >= LB / (n + m - 1) for any lower
// bound LB of the raw sum: the scan prunes a candidate when LB / (n + m - 1) exceeds the k-th best
// mean distance so far, which never drops a true top-k member (tested against brute force).
// - LB_Kim (multi-dimensional form): every path contains (0, 0) and (n-1, m-1), so
//   d(q_0, c_0) + d(q_{n-1}, c_{m-1}) (one term when both have one row) <= raw.
// - LB_Keogh: with the band half-width w (dtw.h: w = max(band, |n - m|); no band: w = infinity),
//   every candidate row j is matched on the path to some query row i with |i - j| <= w, and the
//   cells differ for different j; so the sum over j of the Euclidean distance from c_j to the
//   per-dimension box [L_j, U_j] of the query rows in that window is <= raw.
// Thread safety: all functions are stateless; DtwKnn may run concurrently on distinct stats.
#ifndef MOCAPDB_ENGINE_DTW_LOWER_BOUNDS_H_
#define MOCAPDB_ENGINE_DTW_LOWER_BOUNDS_H_

#include <Eigen/Core>
#include <limits>
#include <utility>
#include <vector>

#include "engine/dtw.h"
#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

// LB_Kim of the raw summed distance. 0 when either is empty. O(D). Thread-safe.
double LbKim(const FeatureSequence& query, const FeatureSequence& candidate) noexcept;

// Per-dimension envelope of the query for candidates of `candidate_length` rows under `band`
// (DtwOptions::band; widened as DtwScore does): row j holds the min (lower) and max (upper) of
// the query rows [j - w, j + w] clipped to the query. Cost O(m w D) time, O(m D) memory.
struct DtwEnvelope {
  FeatureMatrix lower;  // candidate_length x dims
  FeatureMatrix upper;
};
DtwEnvelope BuildEnvelope(const FeatureSequence& query, int candidate_length, int band);

// LB_Keogh of the raw summed distance for a candidate of envelope.lower.rows() rows.
// REQUIRES candidate.length() == envelope rows, equal dims. O(m D). Thread-safe.
double LbKeogh(const DtwEnvelope& envelope, const FeatureSequence& candidate) noexcept;

// DtwScore that gives up as soon as the mean distance per cell provably exceeds
// `abandon_above` (a mean distance, i.e. -score): when every cell of a DP row has a cumulative
// distance over abandon_above * (n + m - 1). Abandoned: *abandoned = true, score = -inf,
// raw_score = +inf, path_cells = 0. Otherwise exactly DtwScore's result. Thread-safe.
MatchScore DtwScoreAbandoning(const FeatureSequence& a, const FeatureSequence& b,
                              const DtwOptions& options, double abandon_above,
                              bool* abandoned) noexcept;

// LB_Kim and LB_Keogh of one query against many candidates, as a lower bound of the mean
// distance -score (the file comment): max(LbKim, LbKeogh) / (n + m - 1). Without a band (or
// one at least max(n, m) - 1 wide) every envelope row is the query's per-dimension box, kept once,
// so a candidate costs O(m D); a narrower band builds the candidate length's envelope, O(m w D).
// Keeps a reference to `query`, which must outlive it. Immutable after construction;
// LowerBound is thread-safe.
class DtwQueryBounds {
 public:
  DtwQueryBounds(const FeatureSequence& query, int band);
  // 0 when either is empty (DtwScore's score is -inf there). Cost as above.
  double LowerBound(const FeatureSequence& candidate) const;
  // LB_Keogh of the raw summed distance (LbKeogh of the candidate length's envelope), the box
  // where it applies; 0 when either is empty. Cost as above.
  double Keogh(const FeatureSequence& candidate) const;

 private:
  const FeatureSequence& query_;
  int band_;
  Eigen::RowVectorXf lower_, upper_;  // the query's per-dimension min and max
};

struct KnnStats {
  int candidates = 0;       // candidates looked at
  int pruned_by_kim = 0;    // skipped by LB_Kim
  int pruned_by_keogh = 0;  // skipped by LB_Keogh
  int abandoned = 0;        // DTW started and abandoned
  int full = 0;             // DTW run to the end
};

// The k best candidates by DtwScore score (best first; equal scores by lower index), as
// (candidate index, MatchScore); identical to scoring every candidate fully and sorting
// (scores bitwise equal). Fewer than k when there are fewer candidates; k <= 0 gives none.
// Null candidates are skipped; empty ones score -inf. `stats` may be null; it is reset first.
// Cost: at most one full DTW per candidate, usually far fewer (see KnnStats). Thread-safe.
std::vector<std::pair<int, MatchScore>> DtwKnn(
    const FeatureSequence& query, const std::vector<const FeatureSequence*>& candidates, int k,
    const DtwOptions& options, KnnStats* stats);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_DTW_LOWER_BOUNDS_H_
