// The subsequence AMSS estimate: see amss_subsequence.h. The cells are one matrix product of the
// direction rows, clamped as internal::CosineRows clamps AMSS's cosines; the passes are
// PartialMatch's own (internal/dinkelbach.h).
#include "engine/amss_subsequence.h"

#include <algorithm>

#include "engine/internal/dinkelbach.h"
#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {
namespace {

// Runs of `stride` rows summed and normalised again (a zero sum stays zero).
internal::RowMatrixF Thinned(const Eigen::Ref<const AmssSketchMatrix>& rows, int stride) {
  const Eigen::Index n = (rows.rows() + stride - 1) / stride;
  internal::RowMatrixF out(n, rows.cols());
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index first = k * stride;
    out.row(k) =
        rows.middleRows(first, std::min<Eigen::Index>(stride, rows.rows() - first)).colwise().sum();
  }
  return internal::NormalizedRows(out);
}

}  // namespace

double AmssSubsequenceEstimate(const Eigen::Ref<const AmssSketchMatrix>& query,
                               const Eigen::Ref<const AmssSketchMatrix>& motion,
                               const AmssSubsequenceOptions& options) noexcept {
  if (query.rows() == 0 || motion.rows() == 0) return 0.0;
  MOCAPDB_DCHECK(query.cols() == motion.cols(),
                 "AmssSubsequenceEstimate: directions of different dimensions");
  thread_local internal::RowMatrixF cells;
  if (options.stride > 1) {
    const internal::RowMatrixF q = Thinned(query, options.stride);
    const internal::RowMatrixF c = Thinned(motion, options.stride);
    cells.resize(q.rows(), c.rows());
    cells.noalias() = q * c.transpose();
  } else {
    cells.resize(query.rows(), motion.rows());
    cells.noalias() = query * motion.transpose();
  }
  cells = cells.cwiseMax(0.0f).cwiseMin(1.0f);
  const double lambda = options.initial_lambda < 0 ? cells.minCoeff() : options.initial_lambda;
  double mean = 0.0;
  internal::DinkelbachSubsequence(cells, std::max(options.passes, 1), lambda,
                                  /*want_path=*/false, &mean);
  return mean;
}

}  // namespace mocapdb::engine
