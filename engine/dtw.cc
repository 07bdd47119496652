// DTW scorer: see dtw.h. The prefix DP of internal/dp.h with the path anchored at (0, 0).
#include "engine/dtw.h"

#include <algorithm>
#include <cstdlib>
#include <limits>

#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {

int EffectiveDtwBand(int band, int n, int m) {
  if (band < 0) return -1;
  return std::max(band, std::abs(n - m));
}

MatchScore DtwScore(const SequenceView& a, const SequenceView& b,
                    const DtwOptions& options) noexcept {
  MatchScore result;
  if (a.empty() || b.empty()) {
    result.raw_score = std::numeric_limits<double>::infinity();
    result.score = -std::numeric_limits<double>::infinity();
    return result;
  }
  MOCAPDB_DCHECK(a.dims() == b.dims(), "DtwScore: sequences of different dimensions");
  const int n = a.length(), m = b.length();
  internal::EuclideanRows cost(a.features, b.features);
  internal::DpSpec spec;
  spec.band = EffectiveDtwBand(options.band, n, m);
  spec.want_path = options.want_path;
  internal::DpResult dp = internal::RunDp(n, m, spec, cost);
  result.raw_score = dp.value;
  result.path_cells = dp.cells;
  result.score = -(dp.value / dp.cells);
  if (options.want_path) {
    result.path.reserve(dp.path.size());
    for (const auto& [i, j] : dp.path) result.path.emplace_back(a.Frame(i), b.Frame(j));
  }
  return result;
}

}  // namespace mocapdb::engine
