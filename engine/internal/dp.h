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
// Cost: O(nm) time, O(m) memory without a path (per-thread rows, reused across calls), plus n*m
// bytes of step codes with one.
// Thread safety: no shared state (the reused rows are thread_local); the cost providers passed
// in are used by one thread.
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

// Per-thread DP rows, reused across calls (grown, never shrunk).
struct DpRows {
  std::vector<double> prev, cur;
  std::vector<int> prev_cells, cur_cells;
  bool busy = false;
};
inline thread_local DpRows tl_dp_rows;

// `cost.Row(i)` returns a pointer to m floats, cost(i, 0..m-1); rows are asked in order 0..n-1.
// REQUIRES n >= 1, m >= 1.
// The inner loop keeps V(i, j-1) in a register: the loop-carried chain is one min/max and one
// add per cell; the predecessor choice (for the cell count and the step code) is computed from
// the same comparisons off that chain, with conditional moves instead of branches (the winner
// is data-dependent, so branches would mispredict about once per cell).
template <bool kMaximize, bool kWantPath, class CostRows>
DpResult RunDpImpl(int n, int m, const DpSpec& spec, CostRows& cost) {
  const double kInf = std::numeric_limits<double>::infinity();
  const double worst = kMaximize ? -kInf : kInf;
  const bool zero_row = spec.border != Border::kOrigin;
  const bool zero_col = spec.border == Border::kZeroAll;
  // Index j + 1 holds column j; index 0 is column -1. The thread's reusable rows, unless a DP
  // is already running on this thread (a cost provider that itself runs a DP).
  DpRows local;
  DpRows& rows = tl_dp_rows.busy ? local : tl_dp_rows;
  rows.busy = true;
  struct Release {
    DpRows* r;
    ~Release() { r->busy = false; }
  } release{&rows};
  rows.prev.assign(m + 1, zero_row ? 0.0 : worst);
  rows.cur.assign(m + 1, worst);
  rows.prev_cells.assign(m + 1, 0);
  rows.cur_cells.assign(m + 1, 0);
  double* prev = rows.prev.data();
  double* cur = rows.cur.data();
  int* prev_cells = rows.prev_cells.data();
  int* cur_cells = rows.cur_cells.data();
  prev[0] = 0.0;  // V(-1, -1) = 0 in every mode
  std::vector<std::uint8_t> steps;
  if (kWantPath) steps.assign(static_cast<size_t>(n) * m, kStepDiag);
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
      std::fill(cur + 1, cur + 1 + std::min(lo, m), worst);
      if (hi + 2 <= m) std::fill(cur + hi + 2, cur + m + 1, worst);
    }
    std::uint8_t* step_row = kWantPath ? steps.data() + static_cast<size_t>(i) * m : nullptr;
    double left = cur[lo];
    int left_cells = cur_cells[lo];
    for (int j = lo; j <= hi; ++j) {
      const double diag = prev[j], up = prev[j + 1];
      const int diag_cells = prev_cells[j], up_cells = prev_cells[j + 1];
      // Ties: the diagonal first, then (i-1, j), then (i, j-1); a later one must be strictly
      // better. std::max(x, y) / std::min(x, y) return x on ties, which gives equal values.
      const bool take_up = kMaximize ? up > diag : up < diag;
      const double best_du = kMaximize ? std::max(diag, up) : std::min(diag, up);
      const int cells_du = diag_cells ^ ((diag_cells ^ up_cells) & -static_cast<int>(take_up));
      const bool take_left = kMaximize ? left > best_du : left < best_du;
      const double best = kMaximize ? std::max(best_du, left) : std::min(best_du, left);
      left_cells = (cells_du ^ ((cells_du ^ left_cells) & -static_cast<int>(take_left))) + 1;
      left = best + static_cast<double>(row[j] - offset);
      cur[j + 1] = left;
      cur_cells[j + 1] = left_cells;
      if constexpr (kWantPath) {
        step_row[j] =
            take_left ? kStepLeft : static_cast<std::uint8_t>(take_up ? kStepUp : kStepDiag);
      }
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
  if constexpr (kWantPath) {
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
  if (spec.maximize) {
    return spec.want_path ? RunDpImpl<true, true>(n, m, spec, cost)
                          : RunDpImpl<true, false>(n, m, spec, cost);
  }
  return spec.want_path ? RunDpImpl<false, true>(n, m, spec, cost)
                        : RunDpImpl<false, false>(n, m, spec, cost);
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_DP_H_
