// File: engine/internal/cost_kernels.h
//
// The inner products behind every local cost (internal/local_cost.h), private to engine/.
// A block of rows of `a` times all rows of `b`, with the epilogue (cosine clamp, or Euclidean
// distance from ||a||^2 + ||b||^2 - 2ab and a square root) applied in registers before the
// store, so the cost block is written once.
//
// Two paths, chosen once per process (IsaInUse):
// - kAvx2Fma: a hand-written 4 x 16 register-blocked kernel (8 ymm accumulators, fused
//   multiply-add) over `b` packed in panels of 16 rows, transposed (PackPanels). The functions
//   carry __attribute__((target("avx2,fma"))), so the rest of the binary stays portable
//   (Release builds use -O2 without -march); they run only when __builtin_cpu_supports says
//   the CPU has both. Measured in bench/engine/scorers_bench.cc (engine/README.md, Decisions).
// - kPortable: one Eigen product per block (SSE2 on x86-64), then the epilogue with Eigen array
//   operations. Always compiled; the only path on other CPUs and compilers.
// Setting the environment variable MOCAPDB_SCORER_ISA=portable before the first score forces the
// portable path (the test suite is run both ways; the bench prints which path it measured).
// The two paths round differently (fused vs separate multiply-add), at the 1e-7 relative level;
// within one process every score is computed by one path, so results are reproducible.
// Thread safety: IsaInUse is initialised once (a function-local static); the kernels are pure.
#ifndef MOCAPDB_ENGINE_INTERNAL_COST_KERNELS_H_
#define MOCAPDB_ENGINE_INTERNAL_COST_KERNELS_H_

#include <algorithm>
#include <cstdlib>
#include <string_view>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define MOCAPDB_HAVE_AVX2_KERNEL 1
#else
#define MOCAPDB_HAVE_AVX2_KERNEL 0
#endif

namespace mocapdb::engine::internal {

enum class Isa : int { kPortable = 0, kAvx2Fma = 1 };

// Columns per packed panel of b (two ymm registers of floats).
inline constexpr int kPanelCols = 16;
// Cells whose squared distance is under this share of ||a||^2 + ||b||^2 are recomputed
// directly (cancellation), so that identical rows give exactly 0.
inline constexpr float kRecomputeRatio = 1e-3f;

enum class Epilogue : int {
  kCosine = 0,        // clamp the product to [-1, 1]
  kCosineAtZero = 1,  // clamp to [0, 1] (AMSS: angles over 90 degrees score 0)
  kDistance = 2,      // sqrt(max(na + nb - 2ab, 0)); -1 where cancellation needs a recompute
};

// The kernel path of this process: kAvx2Fma when the CPU supports AVX2 and FMA, the kernel is
// compiled in, and MOCAPDB_SCORER_ISA is not "portable"; else kPortable. Cost: one check, once.
inline Isa IsaInUse() {
  static const Isa isa = [] {
    const char* env = std::getenv("MOCAPDB_SCORER_ISA");
    if (env != nullptr && std::string_view(env) == "portable") return Isa::kPortable;
#if MOCAPDB_HAVE_AVX2_KERNEL
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Isa::kAvx2Fma;
#endif
    return Isa::kPortable;
  }();
  return isa;
}

inline const char* IsaName(Isa isa) { return isa == Isa::kAvx2Fma ? "avx2+fma" : "portable"; }

inline int RoundUpToPanel(int m) { return (m + kPanelCols - 1) / kPanelCols * kPanelCols; }

// Packs the m rows of b (row stride ldb, d values each) as RoundUpToPanel(m) / 16 panels of
// d x 16 floats: out[p * d * 16 + k * 16 + c] = b[p * 16 + c][k], zero past row m-1.
// REQUIRES out to hold RoundUpToPanel(m) * d floats.
inline void PackPanels(const float* b, int m, int d, int ldb, float* out) {
  const int panels = RoundUpToPanel(m) / kPanelCols;
  for (int p = 0; p < panels; ++p) {
    float* panel = out + static_cast<long>(p) * d * kPanelCols;
    for (int c = 0; c < kPanelCols; ++c) {
      const int row = p * kPanelCols + c;
      if (row < m) {
        const float* src = b + static_cast<long>(row) * ldb;
        for (int k = 0; k < d; ++k) panel[k * kPanelCols + c] = src[k];
      } else {
        for (int k = 0; k < d; ++k) panel[k * kPanelCols + c] = 0.0f;
      }
    }
  }
}

#if MOCAPDB_HAVE_AVX2_KERNEL

// R rows of a (pointers rows[r], d values each) against every panel; writes R rows of
// `padded_m` floats at out + r * ldo. a_sq[r] and b_sq[j] (padded with zeros) are used by
// kDistance only. Returns a bit per row: set when some cell of that row was marked -1 for a
// recompute (kDistance), else 0.
template <int R, Epilogue E>
__attribute__((target("avx2,fma"))) inline unsigned RowsTimesPanelsAvx2(
    const float* const* rows, int d, const float* panels, int padded_m, const float* a_sq,
    const float* b_sq, float* out, long ldo) {
  unsigned flagged = 0;
  const __m256 lo = _mm256_set1_ps(E == Epilogue::kCosineAtZero ? 0.0f : -1.0f);
  const __m256 one = _mm256_set1_ps(1.0f);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 ratio = _mm256_set1_ps(kRecomputeRatio);
  const __m256 minus_one = _mm256_set1_ps(-1.0f);
  for (int j0 = 0; j0 < padded_m; j0 += kPanelCols) {
    const float* panel = panels + static_cast<long>(j0) * d;
    __m256 acc0[R], acc1[R];
    // Fully unrolled (also at -O2) so that the accumulators live in registers.
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) acc0[r] = acc1[r] = _mm256_setzero_ps();
    for (int k = 0; k < d; ++k) {
      const __m256 b0 = _mm256_loadu_ps(panel + k * kPanelCols);
      const __m256 b1 = _mm256_loadu_ps(panel + k * kPanelCols + 8);
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const __m256 av = _mm256_broadcast_ss(rows[r] + k);
        acc0[r] = _mm256_fmadd_ps(av, b0, acc0[r]);
        acc1[r] = _mm256_fmadd_ps(av, b1, acc1[r]);
      }
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      float* dst = out + r * ldo + j0;
      if constexpr (E == Epilogue::kDistance) {
        const __m256 na = _mm256_set1_ps(a_sq[r]);
        const __m256 two = _mm256_set1_ps(2.0f);
        const __m256 nb0 = _mm256_loadu_ps(b_sq + j0), nb1 = _mm256_loadu_ps(b_sq + j0 + 8);
        const __m256 sum0 = _mm256_add_ps(na, nb0), sum1 = _mm256_add_ps(na, nb1);
        const __m256 sq0 = _mm256_sub_ps(sum0, _mm256_mul_ps(two, acc0[r]));
        const __m256 sq1 = _mm256_sub_ps(sum1, _mm256_mul_ps(two, acc1[r]));
        const __m256 ok0 = _mm256_cmp_ps(sq0, _mm256_mul_ps(ratio, sum0), _CMP_GT_OQ);
        const __m256 ok1 = _mm256_cmp_ps(sq1, _mm256_mul_ps(ratio, sum1), _CMP_GT_OQ);
        const __m256 d0 = _mm256_sqrt_ps(_mm256_max_ps(sq0, zero));
        const __m256 d1 = _mm256_sqrt_ps(_mm256_max_ps(sq1, zero));
        _mm256_storeu_ps(dst, _mm256_blendv_ps(minus_one, d0, ok0));
        _mm256_storeu_ps(dst + 8, _mm256_blendv_ps(minus_one, d1, ok1));
        const int bad = (~_mm256_movemask_ps(ok0) & 0xff) | (~_mm256_movemask_ps(ok1) & 0xff);
        flagged |= (bad != 0 ? 1u : 0u) << r;
      } else {
        _mm256_storeu_ps(dst, _mm256_min_ps(_mm256_max_ps(acc0[r], lo), one));
        _mm256_storeu_ps(dst + 8, _mm256_min_ps(_mm256_max_ps(acc1[r], lo), one));
      }
    }
  }
  return flagged;
}

// `count` rows of a (rows[0..count-1]) in groups of 4 (then 2, 1). Same contract as above with
// the flag bits for all `count` rows (count <= 32).
template <Epilogue E>
__attribute__((target("avx2,fma"))) inline unsigned BlockAvx2(const float* const* rows, int count,
                                                              int d, const float* panels,
                                                              int padded_m, const float* a_sq,
                                                              const float* b_sq, float* out,
                                                              long ldo) {
  unsigned flagged = 0;
  int r = 0;
  for (; r + 4 <= count; r += 4) {
    flagged |=
        RowsTimesPanelsAvx2<4, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq, out + r * ldo, ldo)
        << r;
  }
  for (; r + 2 <= count; r += 2) {
    flagged |=
        RowsTimesPanelsAvx2<2, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq, out + r * ldo, ldo)
        << r;
  }
  for (; r < count; ++r) {
    flagged |=
        RowsTimesPanelsAvx2<1, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq, out + r * ldo, ldo)
        << r;
  }
  return flagged;
}

#endif  // MOCAPDB_HAVE_AVX2_KERNEL

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_COST_KERNELS_H_
