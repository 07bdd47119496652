// File: engine/internal/dinkelbach.h
//
// The subsequence alignment of partial matching's maximised criteria (partial.h): the path
// covers every row of the query (rows of `cost`), starts and ends anywhere in the motion
// (columns), and maximises the mean local similarity per cell, by Dinkelbach's parametric
// method: pass p runs the DP maximising sum(s - lambda_p), lambda_{p+1} is the mean of that
// path; lambda rises monotonically and the loop stops when it no longer does or after
// `max_passes`. Shared by PartialMatch (every pass until convergence) and the sketch estimate
// of amss_subsequence.h (a few passes), so that the two agree whenever they see the same cells.
// Private to engine/. Thread safety: as internal/dp.h.
#ifndef MOCAPDB_ENGINE_INTERNAL_DINKELBACH_H_
#define MOCAPDB_ENGINE_INTERNAL_DINKELBACH_H_

#include <utility>

#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"

namespace mocapdb::engine::internal {

// Returns the best path's DP result with value = its own sum of similarities (not offset) and
// *mean_out = its mean (the last lambda). `initial_lambda` is the first pass's offset (partial.cc:
// the least cell, so that the first pass maximises the plain sum). REQUIRES cost has rows and
// columns and max_passes >= 1.
inline DpResult DinkelbachSubsequence(const RowMatrixF& cost, int max_passes, double initial_lambda,
                                      bool want_path, double* mean_out) {
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  MatrixRows rows(cost);
  DpSpec spec;
  spec.maximize = true;
  spec.border = Border::kFreeColumns;
  spec.end = End::kBestLastRow;
  spec.want_path = want_path;
  double lambda = initial_lambda;
  DpResult best;
  for (int pass = 0; pass < max_passes; ++pass) {
    spec.offset = lambda;
    DpResult dp = RunDp(n, m, spec, rows);
    const double raw = dp.value + lambda * dp.cells;  // the path's own sum of similarities
    const double mean = raw / dp.cells;
    if (pass > 0 && mean <= lambda) break;
    dp.value = raw;
    best = std::move(dp);
    lambda = mean;
  }
  *mean_out = lambda;
  return best;
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_DINKELBACH_H_
