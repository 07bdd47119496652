// File: engine/internal/dp.h
//
// The three-step alignment dynamic program shared by DTW, unconstrained AMSS, A-LTK (run on
// reversed sequences) and their subsequence forms (partial.h). Private to engine/: header-only
// because engine/CMakeLists.txt compiles engine/*.cc only.
//
// Cell (i, j) pairs row i of the first series with row j of the second. Its value is
//   V(i, j) = cost(i, j) - offset + best(V(i-1, j-1), V(i-1, j), V(i, j-1))
// where best is min or max. Cells with i < 0 or j < 0 are the border; what they hold is the
// Border mode. Tie-breaking (documented in every scorer, mirrored by the test references): the
// diagonal predecessor wins ties, then (i-1, j), then (i, j-1); a later candidate must be
// strictly better to win. Values are accumulated in double, local costs are float.
//
// Cost: O(nm) time, O(m) memory without a path, plus n*m bytes of step codes with one.
// Thread safety: stateless functions; the cost providers passed in are used by one thread.
#ifndef MOCAPDB_ENGINE_INTERNAL_DP_H_
#define MOCAPDB_ENGINE_INTERNAL_DP_H_

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace mocapdb::engine::internal {

enum class Border : int {
  kOrigin = 0,       // only V(-1,-1) = 0: the path starts at (0, 0); the rest is unreachable
  kZeroAll = 1,      // every border cell is 0: a path may start anywhere on row 0 or column 0
  kFreeColumns = 2,  // row -1 is 0 everywhere (free start column), column -1 unreachable
};

enum class End : int {
  kCorner = 0,       // the path ends at (n-1, m-1)
  kBestLastRow = 1,  // the path ends at the best cell of row n-1 (first such column on ties)
};

struct DpSpec {
  bool maximize = false;
  Border border = Border::kOrigin;
  End end = End::kCorner;
  int band = -1;        // |i - j| <= band when >= 0; cells outside are unreachable
  double offset = 0.0;  // subtracted from every local cost (Dinkelbach iterations in partial.cc)
  bool want_path = false;
  // Minimising only: stop as soon as every cell of a row exceeds this (early abandoning; the
  // costs are >= 0, so the end cannot be cheaper). +inf = never.
  double abandon_above = std::numeric_limits<double>::infinity();
};

struct DpResult {
  double value = 0;  // V at the end cell (worst value, +-inf, when unreachable)
  int cells = 0;     // cells on the best path
  int end_col = -1;  // column of the end cell
  bool reachable = false;
  bool abandoned = false;                 // stopped by DpSpec::abandon_above
  std::vector<std::pair<int, int>> path;  // (i, j) in path order from its start; on request
};

// Step codes stored per cell when a path is wanted.
inline constexpr std::uint8_t kStepDiag = 0;
inline constexpr std::uint8_t kStepUp = 1;    // from (i-1, j)
inline constexpr std::uint8_t kStepLeft = 2;  // from (i, j-1)

// `cost.Row(i)` returns a pointer to m floats, cost(i, 0..m-1); rows are asked in order 0..n-1.
// REQUIRES n >= 1, m >= 1.
template <bool kMaximize, class CostRows>
DpResult RunDpImpl(int n, int m, const DpSpec& spec, CostRows& cost) {
  const double kInf = std::numeric_limits<double>::infinity();
  const double worst = kMaximize ? -kInf : kInf;
  const bool zero_row = spec.border != Border::kOrigin;
  const bool zero_col = spec.border == Border::kZeroAll;
  // Index j + 1 holds column j; index 0 is column -1.
  std::vector<double> prev(m + 1, zero_row ? 0.0 : worst), cur(m + 1, worst);
  std::vector<int> prev_cells(m + 1, 0), cur_cells(m + 1, 0);
  prev[0] = 0.0;  // V(-1, -1) = 0 in every mode
  std::vector<std::uint8_t> steps;
  if (spec.want_path) steps.assign(static_cast<size_t>(n) * m, kStepDiag);
  const bool banded = spec.band >= 0;
  const float offset = static_cast<float>(spec.offset);
  for (int i = 0; i < n; ++i) {
    const float* row = cost.Row(i);
    cur[0] = zero_col ? 0.0 : worst;
    cur_cells[0] = 0;
    int lo = 0, hi = m - 1;
    if (banded) {
      lo = std::max(0, i - spec.band);
      hi = std::min(m - 1, i + spec.band);
      std::fill(cur.begin() + 1, cur.begin() + 1 + std::min(lo, m), worst);
      if (hi + 2 <= m) std::fill(cur.begin() + hi + 2, cur.end(), worst);
    }
    std::uint8_t* step_row = spec.want_path ? steps.data() + static_cast<size_t>(i) * m : nullptr;
    for (int j = lo; j <= hi; ++j) {
      // Branch-free selection (conditional moves): the winner is data-dependent, so branches
      // would mispredict about once per cell.
      double best = prev[j];
      int cells = prev_cells[j];
      std::uint8_t step = kStepDiag;
      const double up = prev[j + 1];
      const double left = cur[j];
      const bool take_up = kMaximize ? up > best : up < best;
      best = take_up ? up : best;
      cells = take_up ? prev_cells[j + 1] : cells;
      step = take_up ? kStepUp : step;
      const bool take_left = kMaximize ? left > best : left < best;
      best = take_left ? left : best;
      cells = take_left ? cur_cells[j] : cells;
      step = take_left ? kStepLeft : step;
      cur[j + 1] = best + static_cast<double>(row[j] - offset);
      cur_cells[j + 1] = cells + 1;
      if (step_row != nullptr) step_row[j] = step;
    }
    if (!kMaximize && spec.abandon_above < kInf) {
      double row_min = kInf;
      for (int j = lo; j <= hi; ++j) row_min = std::min(row_min, cur[j + 1]);
      if (row_min > spec.abandon_above) {
        DpResult abandoned;
        abandoned.value = worst;
        abandoned.abandoned = true;
        return abandoned;
      }
    }
    std::swap(prev, cur);
    std::swap(prev_cells, cur_cells);
  }
  DpResult result;
  int end = m - 1;
  if (spec.end == End::kBestLastRow) {
    end = 0;
    for (int j = 1; j < m; ++j) {
      if (kMaximize ? prev[j + 1] > prev[end + 1] : prev[j + 1] < prev[end + 1]) end = j;
    }
  }
  result.value = prev[end + 1];
  result.end_col = end;
  result.reachable = result.value != worst;
  if (!result.reachable) return result;
  result.cells = prev_cells[end + 1];
  if (spec.want_path) {
    result.path.reserve(result.cells);
    int i = n - 1, j = end;
    while (i >= 0 && j >= 0) {
      result.path.emplace_back(i, j);
      const std::uint8_t step = steps[static_cast<size_t>(i) * m + j];
      if (step == kStepDiag) {
        --i, --j;
      } else if (step == kStepUp) {
        --i;
      } else {
        --j;
      }
    }
    std::reverse(result.path.begin(), result.path.end());
  }
  return result;
}

template <class CostRows>
DpResult RunDp(int n, int m, const DpSpec& spec, CostRows& cost) {
  return spec.maximize ? RunDpImpl<true>(n, m, spec, cost) : RunDpImpl<false>(n, m, spec, cost);
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_DP_H_
