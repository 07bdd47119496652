// A-LTK scorer: see altk.h. The suffix recursion is run as the prefix DP of internal/dp.h on both
// sequences reversed, with every border cell 0 (an empty rest scores 0).
#include "engine/altk.h"

#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {

MatchScore AltkScore(const SequenceView& a, const SequenceView& b,
                     const AltkOptions& options) noexcept {
  MatchScore result;
  if (a.empty() || b.empty()) return result;
  MOCAPDB_DCHECK(a.dims() == b.dims(), "AltkScore: sequences of different dimensions");
  MOCAPDB_DCHECK(a.norms.size() == a.length() && b.norms.size() == b.length(),
                 "AltkScore: norms not computed");
  const int n = a.length(), m = b.length();
  internal::CosineRows cost(internal::CosineRows::kRows, a, b, /*reversed=*/true,
                            /*clamp_at_zero=*/false);
  internal::DpSpec spec;
  spec.maximize = true;
  spec.border = internal::Border::kZeroAll;
  spec.want_path = options.want_path;
  internal::DpResult dp = internal::RunDp(n, m, spec, cost);
  result.raw_score = dp.value;
  result.path_cells = dp.cells;
  result.score = dp.cells > 0 ? dp.value / dp.cells : 0.0;
  if (options.want_path) {
    // Reversed coordinates, listed from the reversed end: that is original order from (0, 0).
    result.path.reserve(dp.path.size());
    for (auto it = dp.path.rbegin(); it != dp.path.rend(); ++it) {
      result.path.emplace_back(a.Frame(n - 1 - it->first), b.Frame(m - 1 - it->second));
    }
  }
  return result;
}

}  // namespace mocapdb::engine
