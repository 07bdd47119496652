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
// Cost: O(nm) time. Memory: with the path wanted, n*m bytes of step codes and O(m) doubles
// (the path is walked back through the step codes). Score only: the same while the step codes
// fit a 4 MiB per-thread buffer, else O(m): each cell carries the cell count of its best path
// beside its value, from the same comparisons (so the same tie rules give the same count as the
// walk back). Per-thread scratch is reused across calls (no allocation once a thread has seen a
// pair of that size).
// Thread safety: no shared state (the reused rows are thread_local); the cost providers passed
// in are used by one thread.
#ifndef MOCAPDB_ENGINE_INTERNAL_DP_H_
#define MOCAPDB_ENGINE_INTERNAL_DP_H_

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "engine/internal/cost_kernels.h"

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

// Per-thread DP rows and step codes, reused across calls (grown, never shrunk).
struct DpScratch {
  std::vector<double> prev, cur;
  std::vector<int> prev_cells, cur_cells;  // score only: path cell counts beside the values
  std::vector<std::uint8_t> steps;
  bool busy = false;
};
inline thread_local DpScratch tl_dp_scratch;
// Largest step-code buffer a thread keeps between calls (4 MiB: pairs of 2,000 x 2,000 rows).
inline constexpr size_t kMaxKeptStepBytes = size_t{4} << 20;

// One cell: V = cost - offset + best(diag, up, left), and its step code. `left` holds
// V(i, j-1) on entry and V(i, j) on return (kept in a register by the callers: the loop-carried
// chain is one min/max and one add). The step code comes from the same comparisons, off that
// chain and without branches (the winner is data-dependent: a branch would mispredict about
// once per cell).
template <bool kMaximize>
[[gnu::always_inline]] inline void DpCell(double diag, double up, float cost, float offset,
                                          double& left, std::uint8_t* step) {
  // Ties: the diagonal first, then (i-1, j), then (i, j-1); a later one must be strictly
  // better. std::max(x, y) / std::min(x, y) return x on ties, which gives equal values.
  const bool take_up = kMaximize ? up > diag : up < diag;
  const double best_du = kMaximize ? std::max(diag, up) : std::min(diag, up);
  const bool take_left = kMaximize ? left > best_du : left < best_du;
  const double best = kMaximize ? std::max(best_du, left) : std::min(best_du, left);
  left = best + static_cast<double>(cost - offset);
  // kStepLeft = 2 when take_left, else kStepUp = 1 / kStepDiag = 0.
  *step = static_cast<std::uint8_t>((take_left << 1) | (take_up & !take_left));
}

// The same cell for score-only runs: instead of a step code, `left_cells` (the path cell count
// of V(i, j-1) on entry) becomes the count of V(i, j): one more than the winner's.
template <bool kMaximize>
[[gnu::always_inline]] inline void DpCellCounted(double diag, double up, int diag_cells,
                                                 int up_cells, float cost, float offset,
                                                 double& left, int& left_cells) {
  const bool take_up = kMaximize ? up > diag : up < diag;
  const double best_du = kMaximize ? std::max(diag, up) : std::min(diag, up);
  const bool take_left = kMaximize ? left > best_du : left < best_du;
  const double best = kMaximize ? std::max(best_du, left) : std::min(best_du, left);
  left = best + static_cast<double>(cost - offset);
  // Selects by masks, not branches: the winner is data-dependent (ties are common where the
  // cosines are clamped at zero), and a branch mispredicts about once per cell.
  const int cells_du = diag_cells + (-static_cast<int>(take_up) & (up_cells - diag_cells));
  left_cells = cells_du + (-static_cast<int>(take_left) & (left_cells - cells_du)) + 1;
}

// `cost.Row(i)` returns a pointer to m floats, cost(i, 0..m-1); rows are asked in order 0..n-1.
// REQUIRES n >= 1, m >= 1.
// kCounted = false: the step code of every cell is kept (n*m bytes of per-thread scratch) and
// the best path is walked back through them (for its cells and, on request, the path itself).
// kCounted = true (score only): every cell carries its path cell count instead, O(m) memory.
// Without a band, rows are run in pairs (i, i+1), row i+1 one column behind row i, so that two
// independent chains overlap; REQUIRES then that the pointer of Row(i) for even i stays valid
// while Row(i+1) is asked (true for the block providers of local_cost.h, whose blocks start at
// multiples of kBlockRows, and for a precomputed matrix).
template <bool kMaximize, bool kCounted, class CostRows>
DpResult RunDpImpl(int n, int m, const DpSpec& spec, CostRows& cost) {
  const double kInf = std::numeric_limits<double>::infinity();
  const double worst = kMaximize ? -kInf : kInf;
  const bool zero_row = spec.border != Border::kOrigin;
  const bool zero_col = spec.border == Border::kZeroAll;
  // The thread's reusable buffers, unless a DP is already running on this thread.
  DpScratch local;
  DpScratch& scratch = tl_dp_scratch.busy ? local : tl_dp_scratch;
  scratch.busy = true;
  struct Release {
    DpScratch* s;
    ~Release() { s->busy = false; }
  } release{&scratch};
  // Index j + 1 holds column j; index 0 is column -1.
  scratch.prev.assign(m + 1, zero_row ? 0.0 : worst);
  scratch.cur.assign(m + 1, worst);
  // Step codes of larger pairs go to a buffer freed on return, so that a thread does not keep
  // the memory of its largest pair forever.
  std::vector<std::uint8_t> large_steps;
  std::uint8_t* steps = nullptr;
  int* prev_cells = nullptr;
  int* cur_cells = nullptr;
  if constexpr (kCounted) {
    // Border cells start paths of 0 cells.
    scratch.prev_cells.assign(m + 1, 0);
    scratch.cur_cells.assign(m + 1, 0);
    prev_cells = scratch.prev_cells.data();
    cur_cells = scratch.cur_cells.data();
  } else {
    const size_t cells_total = static_cast<size_t>(n) * m;
    if (cells_total > kMaxKeptStepBytes) {
      large_steps.resize(cells_total);
      steps = large_steps.data();
    } else {
      if (scratch.steps.size() < cells_total) scratch.steps.resize(cells_total);
      steps = scratch.steps.data();
    }
  }
  // One cell of row i at column j: `diag`/`up` are V(i-1, j-1)/V(i-1, j) with their counts at
  // `dc`/`uc` (counted) or the step code goes to `step_row[j]`.
  const float offset = static_cast<float>(spec.offset);
  auto cell = [offset](double diag, double up, int dc, int uc, float c, double& left,
                       int& left_cells, std::uint8_t* step) {
    if constexpr (kCounted) {
      DpCellCounted<kMaximize>(diag, up, dc, uc, c, offset, left, left_cells);
    } else {
      (void)dc, (void)uc, (void)left_cells;
      DpCell<kMaximize>(diag, up, c, offset, left, step);
    }
  };
  // Count reads and writes vanish when not counted (the pointers are null then).
  auto count_at = [](const int* cells, int k) {
    if constexpr (kCounted) return cells[k];
    (void)cells, (void)k;
    return 0;
  };
  auto set_count = [](int* cells, int k, int value) {
    if constexpr (kCounted) cells[k] = value;
    (void)cells, (void)k, (void)value;
  };
  auto step_at = [steps, m](int i, int j) -> std::uint8_t* {
    if constexpr (kCounted) {
      (void)i, (void)j, (void)m, (void)steps;
      return nullptr;
    }
    return steps + static_cast<size_t>(i) * m + j;
  };
  double* prev = scratch.prev.data();
  double* cur = scratch.cur.data();
  prev[0] = 0.0;  // V(-1, -1) = 0 in every mode
  const bool banded = spec.band >= 0;
  const double border_col = zero_col ? 0.0 : worst;
  for (int i = 0; i < n; ++i) {
    if (!banded && i + 1 < n) {
      // Rows i (into cur) and i+1 (into prev, in place: iteration j of row i+1 writes prev[j],
      // which row i has read for the last time in the same iteration, just before).
      const float* row_a = cost.Row(i);
      const float* row_b = cost.Row(i + 1);
      cur[0] = border_col;
      set_count(cur_cells, 0, 0);
      double left_a = border_col, left_b = border_col;
      int cells_a = 0, cells_b = 0;
      cell(prev[0], prev[1], count_at(prev_cells, 0), count_at(prev_cells, 1), row_a[0], left_a,
           cells_a, step_at(i, 0));
      cur[1] = left_a;
      set_count(cur_cells, 1, cells_a);
      double diag_b = cur[0];  // V(i, -1): the diagonal of cell (i+1, 0)
      int diag_b_cells = 0;
      prev[0] = border_col;  // V(i+1, -1), after row i has used V(i-1, -1)
      set_count(prev_cells, 0, 0);
      for (int j = 1; j < m; ++j) {
        cell(prev[j], prev[j + 1], count_at(prev_cells, j), count_at(prev_cells, j + 1), row_a[j],
             left_a, cells_a, step_at(i, j));
        cur[j + 1] = left_a;
        set_count(cur_cells, j + 1, cells_a);
        // Cell (i+1, j-1): diagonal V(i, j-2), up V(i, j-1), left V(i+1, j-2).
        const double up_b = cur[j];
        const int up_b_cells = count_at(cur_cells, j);
        cell(diag_b, up_b, diag_b_cells, up_b_cells, row_b[j - 1], left_b, cells_b,
             step_at(i + 1, j - 1));
        prev[j] = left_b;
        set_count(prev_cells, j, cells_b);
        diag_b = up_b;
        diag_b_cells = up_b_cells;
      }
      cell(diag_b, cur[m], diag_b_cells, count_at(cur_cells, m), row_b[m - 1], left_b, cells_b,
           step_at(i + 1, m - 1));
      prev[m] = left_b;
      set_count(prev_cells, m, cells_b);
      if (!kMaximize && spec.abandon_above < kInf) {
        double min_a = kInf, min_b = kInf;
        for (int j = 0; j < m; ++j) min_a = std::min(min_a, cur[j + 1]);
        for (int j = 0; j < m; ++j) min_b = std::min(min_b, prev[j + 1]);
        if (min_a > spec.abandon_above || min_b > spec.abandon_above) {
          DpResult abandoned;
          abandoned.value = worst;
          abandoned.abandoned = true;
          return abandoned;
        }
      }
      ++i;  // prev now holds row i+1, as after two single rows
      continue;
    }
    const float* row = cost.Row(i);
    cur[0] = border_col;
    set_count(cur_cells, 0, 0);
    int lo = 0, hi = m - 1;
    if (banded) {
      lo = std::max(0, i - spec.band);
      hi = std::min(m - 1, i + spec.band);
      std::fill(cur + 1, cur + 1 + std::min(lo, m), worst);
      if (hi + 2 <= m) std::fill(cur + hi + 2, cur + m + 1, worst);
    }
    double left = cur[lo];
    int left_cells = count_at(cur_cells, lo);
    for (int j = lo; j <= hi; ++j) {
      cell(prev[j], prev[j + 1], count_at(prev_cells, j), count_at(prev_cells, j + 1), row[j], left,
           left_cells, step_at(i, j));
      cur[j + 1] = left;
      set_count(cur_cells, j + 1, left_cells);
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
  if constexpr (kCounted) {
    result.cells = prev_cells[end + 1];
    return result;
  }
  // Walk the steps back from the end cell to the border.
  if (spec.want_path) result.path.reserve(n + m - 1);
  int i = n - 1, j = end, cells = 0;
  while (i >= 0 && j >= 0) {
    ++cells;
    if (spec.want_path) result.path.emplace_back(i, j);
    const std::uint8_t step = steps[static_cast<size_t>(i) * m + j];
    i -= step != kStepLeft ? 1 : 0;
    j -= step != kStepUp ? 1 : 0;
  }
  result.cells = cells;
  std::reverse(result.path.begin(), result.path.end());
  return result;
}

// ---- the anti-diagonal wavefront (AVX-512) ----
//
// The same recurrence, cell by cell the same operations (so the same values, step codes and
// path), run on strips of kWaveRows rows: at step k, lane r of the strip computes cell
// (i0 + r, k - r), so the 32 cells of a step depend only on the step before (left: the lane's
// own previous value; up: the previous value of lane r - 1; diagonal: lane r - 1 two steps
// back), held in 4 zmm registers of doubles. A strip takes m + 31 steps; the cells of steps
// outside the matrix are computed and ignored. The costs of 8 steps are loaded as 8 rows of 8
// floats, each row shifted by its lane (row r from column k0 - r), and transposed in registers.
// The step codes are stored per step as two 32-bit masks (left won; up won), the walk back reads
// them at (strip, j + r, r). Unbanded, step-code (not counted) runs only; the caller checks the
// CPU (IsaSupported(kAvx512)).
// REQUIRES: the pointers of Row(i) for the 32 rows of an aligned strip (i0 = 0, 32, ...) stay
// valid together (the providers of local_cost.h compute blocks of kBlockRows = 32 rows at
// multiples of 32; MatrixRows always).
inline constexpr int kWaveRows = 32;

struct WaveScratch {
  std::vector<double> above, below, bottom;
  std::vector<std::uint32_t> masks;  // per strip and step: left bits, then up bits
  bool busy = false;
};
inline thread_local WaveScratch tl_wave_scratch;

#if MOCAPDB_HAVE_AVX2_KERNEL
template <bool kMaximize, class CostRows>
__attribute__((target("avx512f,avx512vl"))) DpResult RunDpWave(int n, int m, const DpSpec& spec,
                                                               CostRows& cost) {
  constexpr int kVecs = kWaveRows / 8;
  const double kInf = std::numeric_limits<double>::infinity();
  const double worst = kMaximize ? -kInf : kInf;
  const bool zero_row = spec.border != Border::kOrigin;
  const double border_col = spec.border == Border::kZeroAll ? 0.0 : worst;
  WaveScratch local;
  WaveScratch& scratch = tl_wave_scratch.busy ? local : tl_wave_scratch;
  scratch.busy = true;
  struct Release {
    WaveScratch* s;
    ~Release() { s->busy = false; }
  } release{&scratch};
  const int steps = m + kWaveRows - 1;
  const int strips = (n + kWaveRows - 1) / kWaveRows;
  // Index j + 1 holds column j, index 0 column -1; padded so that lane 0 may read past m.
  const size_t row_size = static_cast<size_t>(steps) + 2;
  scratch.above.assign(row_size, zero_row ? 0.0 : worst);
  scratch.below.assign(row_size, worst);
  scratch.bottom.resize(static_cast<size_t>(steps) * 8);
  const size_t mask_words = static_cast<size_t>(strips) * steps * 2;
  std::vector<std::uint32_t> large_masks;
  std::uint32_t* masks = nullptr;
  if (mask_words * sizeof(std::uint32_t) > kMaxKeptStepBytes) {
    large_masks.resize(mask_words);
    masks = large_masks.data();
  } else {
    if (scratch.masks.size() < mask_words) scratch.masks.resize(mask_words);
    masks = scratch.masks.data();
  }
  double* above = scratch.above.data();
  double* below = scratch.below.data();
  double* bottom = scratch.bottom.data();
  above[0] = 0.0;  // V(-1, -1) = 0 in every mode
  const float offset = static_cast<float>(spec.offset);
  const __m256 offset_v = _mm256_set1_ps(offset);
  const __m512d border_v = _mm512_set1_pd(border_col);
  alignas(64) double costs[8][kVecs][8];
  // Zero-masked forms with every lane set (the same instructions): GCC 12's unmasked convert
  // and align pass an undefined vector, which -Werror=maybe-uninitialized rejects.
  constexpr __mmask8 kAll8 = 0xff;
  for (int s = 0; s < strips; ++s) {
    const int i0 = s * kWaveRows;
    const int h = std::min(kWaveRows, n - i0);
    const float* rows[kWaveRows];
    for (int r = 0; r < kWaveRows; ++r) rows[r] = r < h ? cost.Row(i0 + r) : nullptr;
    std::uint32_t* strip_masks = masks + static_cast<size_t>(s) * steps * 2;
    __m512d cur[kVecs], up_prev[kVecs];
    for (int v = 0; v < kVecs; ++v) cur[v] = border_v;
    // The diagonal of step 0: lane 0 holds V(i0 - 1, -1), the rest the border column.
    up_prev[0] = _mm512_mask_mov_pd(border_v, 1, _mm512_set1_pd(above[0]));
    for (int v = 1; v < kVecs; ++v) up_prev[v] = border_v;
    const int bottom_vec = (h - 1) / 8, bottom_lane = (h - 1) % 8;
    for (int k0 = 0; k0 < steps; k0 += 8) {
      // Costs of steps k0..k0+7: lane r needs column k - r of its row.
      for (int v = 0; v < kVecs; ++v) {
        __m256 block[8];
#pragma GCC unroll 8
        for (int t = 0; t < 8; ++t) {
          const int r = 8 * v + t;
          const int first = k0 - r;  // column of step k0
          const int lo = std::max(0, -first), hi = std::min(8, m - first);
          if (r >= h || hi <= lo) {
            block[t] = _mm256_setzero_ps();
            continue;
          }
          const __mmask8 valid = static_cast<__mmask8>(((1u << hi) - 1u) & ~((1u << lo) - 1u));
          // Masked: the lanes outside [0, m) are not read.
          block[t] = _mm256_maskz_loadu_ps(
              valid, reinterpret_cast<const float*>(reinterpret_cast<std::uintptr_t>(rows[r]) +
                                                    static_cast<std::intptr_t>(first) * 4));
        }
        Transpose8x8Avx2(block);  // internal/cost_kernels.h
        for (int t = 0; t < 8; ++t) {
          _mm512_store_pd(costs[t][v],
                          _mm512_maskz_cvtps_pd(kAll8, _mm256_sub_ps(block[t], offset_v)));
        }
      }
      const int k_end = std::min(steps, k0 + 8);
      for (int k = k0; k < k_end; ++k) {
        const __m512d from_above = _mm512_set1_pd(above[k + 1]);
        std::uint32_t left_bits = 0, up_bits = 0;
        __m512d next[kVecs];
#pragma GCC unroll 4
        for (int v = 0; v < kVecs; ++v) {
          // Up: lane r - 1 of the previous step (lane 0: V(i0 - 1, k), or the last lane of the
          // vector before).
          const __m512d carry = v == 0 ? from_above : cur[v - 1];
          const __m512d up = _mm512_castsi512_pd(_mm512_maskz_alignr_epi64(
              kAll8, _mm512_castpd_si512(cur[v]), _mm512_castpd_si512(carry), 7));
          const __m512d diag = up_prev[v];
          const __m512d left = cur[v];
          const __mmask8 take_up = kMaximize ? _mm512_cmp_pd_mask(up, diag, _CMP_GT_OQ)
                                             : _mm512_cmp_pd_mask(up, diag, _CMP_LT_OQ);
          const __m512d best_du = _mm512_mask_blend_pd(take_up, diag, up);
          const __mmask8 take_left = kMaximize ? _mm512_cmp_pd_mask(left, best_du, _CMP_GT_OQ)
                                               : _mm512_cmp_pd_mask(left, best_du, _CMP_LT_OQ);
          const __m512d best = _mm512_mask_blend_pd(take_left, best_du, left);
          next[v] = _mm512_add_pd(best, _mm512_load_pd(costs[k - k0][v]));
          up_prev[v] = up;
          left_bits |= static_cast<std::uint32_t>(take_left) << (8 * v);
          up_bits |= static_cast<std::uint32_t>(take_up & ~take_left) << (8 * v);
        }
        if (k < kWaveRows) {
          // Lanes r > k are left of column 0: they hold the border column.
          const std::uint32_t before = k + 1 >= 32 ? 0u : ~0u << (k + 1);
#pragma GCC unroll 4
          for (int v = 0; v < kVecs; ++v) {
            const __mmask8 lanes = static_cast<__mmask8>(before >> (8 * v));
            next[v] = _mm512_mask_mov_pd(next[v], lanes, border_v);
          }
        }
#pragma GCC unroll 4
        for (int v = 0; v < kVecs; ++v) cur[v] = next[v];
        _mm512_storeu_pd(bottom + static_cast<size_t>(k) * 8, cur[bottom_vec]);
        strip_masks[2 * k] = left_bits;
        strip_masks[2 * k + 1] = up_bits;
      }
    }
    // The strip's last row, for the next strip.
    below[0] = border_col;
    for (int j = 0; j < m; ++j)
      below[j + 1] = bottom[static_cast<size_t>(j + h - 1) * 8 + bottom_lane];
    std::fill(below + m + 1, below + row_size, worst);
    std::swap(above, below);
    if (!kMaximize && spec.abandon_above < kInf) {
      double row_min = kInf;
      for (int j = 0; j < m; ++j) row_min = std::min(row_min, above[j + 1]);
      if (row_min > spec.abandon_above) {
        DpResult abandoned;
        abandoned.value = worst;
        abandoned.abandoned = true;
        return abandoned;
      }
    }
  }
  DpResult result;
  int end = m - 1;
  if (spec.end == End::kBestLastRow) {
    end = 0;
    for (int j = 1; j < m; ++j) {
      if (kMaximize ? above[j + 1] > above[end + 1] : above[j + 1] < above[end + 1]) end = j;
    }
  }
  result.value = above[end + 1];
  result.end_col = end;
  result.reachable = result.value != worst;
  if (!result.reachable) return result;
  if (spec.want_path) result.path.reserve(n + m - 1);
  int i = n - 1, j = end, cells = 0;
  while (i >= 0 && j >= 0) {
    ++cells;
    if (spec.want_path) result.path.emplace_back(i, j);
    const int r = i % kWaveRows;
    const std::uint32_t* at = masks + (static_cast<size_t>(i / kWaveRows) * steps + j + r) * 2;
    const bool left = (at[0] >> r) & 1u;
    const bool up = (at[1] >> r) & 1u;
    i -= left ? 0 : 1;
    j -= up ? 0 : 1;
  }
  result.cells = cells;
  std::reverse(result.path.begin(), result.path.end());
  return result;
}
#endif  // MOCAPDB_HAVE_AVX2_KERNEL

// Which form runs: the step codes when the path is wanted or fit the per-thread buffer (walking
// them back is cheaper than carrying counts, BM_DpSteps/BM_DpCounted; engine/README.md, Decisions),
// the counted form for larger score-only pairs, so that memory stays O(m) beyond 4 MiB a thread.
template <class CostRows>
DpResult RunDp(int n, int m, const DpSpec& spec, CostRows& cost) {
  if (spec.want_path || static_cast<size_t>(n) * m <= kMaxKeptStepBytes) {
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (spec.band < 0 && IsaInUse() == Isa::kAvx512) {
      return spec.maximize ? RunDpWave<true>(n, m, spec, cost) : RunDpWave<false>(n, m, spec, cost);
    }
#endif
    return spec.maximize ? RunDpImpl<true, false>(n, m, spec, cost)
                         : RunDpImpl<false, false>(n, m, spec, cost);
  }
  return spec.maximize ? RunDpImpl<true, true>(n, m, spec, cost)
                       : RunDpImpl<false, true>(n, m, spec, cost);
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_DP_H_
