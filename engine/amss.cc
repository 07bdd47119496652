// AMSS scorer: see amss.h. The unconstrained form is the prefix DP of internal/dp.h; the
// slope-limited form has its own DP below (three rows of values, two rows of similarities).
#include "engine/amss.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {
namespace {

constexpr std::uint8_t kSlopeDiag = 0;    // from (i-1, j-1)
constexpr std::uint8_t kSlopeTwoOne = 1;  // from (i-2, j-1), via (i-1, j)
constexpr std::uint8_t kSlopeOneTwo = 2;  // from (i-1, j-2), via (i, j-1)

// 0-based cells (i, j) for differences i of a and j of b; value A at 1-based (i+1, j+1).
internal::DpResult SlopeLimited(int n, int m, internal::CosineRows& cost, bool want_path) {
  const double kNegInf = -std::numeric_limits<double>::infinity();
  internal::DpResult result;
  if (n > 2 * m || m > 2 * n) return result;  // beyond the slope limit: unreachable
  // Rows indexed by 1-based column j = 0..m (index 0 is the border column).
  std::vector<double> row2(m + 1, kNegInf), row1(m + 1, kNegInf), row0(m + 1, kNegInf);
  std::vector<int> cells2(m + 1, 0), cells1(m + 1, 0), cells0(m + 1, 0);
  row1[0] = 0.0;  // A(0, 0) = 0; row1 plays 1-based row i-1 = 0 at the start
  std::vector<float> sim_prev(m, 0.0f);
  std::vector<std::uint8_t> steps;
  if (want_path) steps.assign(static_cast<size_t>(n) * m, kSlopeDiag);
  for (int i = 0; i < n; ++i) {
    const float* sim = cost.Row(i);
    row0[0] = kNegInf;
    for (int j = 0; j < m; ++j) {
      const double s = sim[j];
      double best = row1[j] + 2.0 * s;  // from 1-based (i, j) = 0-based (i-1, j-1)
      int cells = cells1[j] + 1;
      std::uint8_t step = kSlopeDiag;
      if (i >= 1) {
        const double two_one = row2[j] + 2.0 * sim_prev[j] + s;
        if (two_one > best) best = two_one, cells = cells2[j] + 2, step = kSlopeTwoOne;
      }
      if (j >= 1) {
        const double one_two = row1[j - 1] + 2.0 * sim[j - 1] + s;
        if (one_two > best) best = one_two, cells = cells1[j - 1] + 2, step = kSlopeOneTwo;
      }
      row0[j + 1] = best;
      cells0[j + 1] = cells;
      if (want_path) steps[static_cast<size_t>(i) * m + j] = step;
    }
    std::copy(sim, sim + m, sim_prev.begin());
    std::swap(row2, row1);
    std::swap(row1, row0);
    std::swap(cells2, cells1);
    std::swap(cells1, cells0);
  }
  result.value = row1[m];
  result.reachable = result.value != kNegInf;
  result.end_col = m - 1;
  if (!result.reachable) return result;
  result.cells = cells1[m];
  if (want_path) {
    int i = n - 1, j = m - 1;
    while (i >= 0 && j >= 0) {
      result.path.emplace_back(i, j);
      const std::uint8_t step = steps[static_cast<size_t>(i) * m + j];
      if (step == kSlopeTwoOne) {
        result.path.emplace_back(i - 1, j);
        i -= 2, j -= 1;
      } else if (step == kSlopeOneTwo) {
        result.path.emplace_back(i, j - 1);
        i -= 1, j -= 2;
      } else {
        i -= 1, j -= 1;
      }
    }
    std::reverse(result.path.begin(), result.path.end());
  }
  return result;
}

}  // namespace

MatchScore AmssScore(const SequenceView& a, const SequenceView& b,
                     const AmssOptions& options) noexcept {
  MatchScore result;
  if (a.length() < 2 || b.length() < 2) return result;
  MOCAPDB_DCHECK(a.dims() == b.dims(), "AmssScore: sequences of different dimensions");
  const int n = a.length() - 1, m = b.length() - 1;
  internal::CosineRows cost(internal::CosineRows::kDifferences, a.features, b.features,
                            /*clamp_at_zero=*/true);
  internal::DpResult dp;
  if (options.form == AmssForm::kSlopeLimited) {
    dp = SlopeLimited(n, m, cost, options.want_path);
    if (!dp.reachable) return result;
    result.score = dp.value / (n + m);
  } else {
    internal::DpSpec spec;
    spec.maximize = true;
    spec.want_path = options.want_path;
    dp = internal::RunDp(n, m, spec, cost);
    result.score = dp.value / dp.cells;
  }
  result.raw_score = dp.value;
  result.path_cells = dp.cells;
  if (options.want_path) {
    result.path.reserve(dp.path.size());
    for (const auto& [i, j] : dp.path) result.path.emplace_back(a.Frame(i), b.Frame(j));
  }
  return result;
}

}  // namespace mocapdb::engine
