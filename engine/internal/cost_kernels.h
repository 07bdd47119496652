// File: engine/internal/cost_kernels.h
//
// The inner products behind every local cost (internal/local_cost.h), private to engine/.
// A block of rows of `a` times all rows of `b`, with the epilogue (the cosine: the product
// scaled by both rows' inverse norms and clamped, so rows need not be normalised first; or the
// Euclidean distance from ||a||^2 + ||b||^2 - 2ab and a square root) applied in registers before
// the store, so the cost block is written once.
//
// Three paths, chosen once per process (IsaInUse):
// - kAvx512: 4 rows x 32 columns per step (8 zmm accumulators, fused multiply-add with the row
//   value broadcast from memory) over the same packed panels of 16 rows of `b` (PackPanels),
//   two panels at a time. target("avx512f"), run only when __builtin_cpu_supports reports
//   AVX-512 F and VL (the path also selects the wavefront DP of internal/dp.h).
// - kAvx2Fma: a hand-written 4 x 16 register-blocked kernel (8 ymm accumulators, fused
//   multiply-add) over `b` packed in panels of 16 rows, transposed (PackPanels). The functions
//   carry __attribute__((target("avx2,fma"))), so the rest of the binary stays portable
//   (Release builds use -O2 without -march); they run only when __builtin_cpu_supports says
//   the CPU has both. Measured in bench/engine/scorers_bench.cc (engine/README.md, Decisions).
// - kPortable: one Eigen product per block (SSE2 on x86-64), then the epilogue with Eigen array
//   operations. Always compiled; the only path on other CPUs and compilers.
// - bf16 cosines, an explicit option of the AVX-512 path (MOCAPDB_SCORER_BF16=1 on a CPU with
//   AVX512_BF16; BfloatCosinesInUse): the cosine products from bf16 pairs with fp32 sums, each
//   cosine within 1e-2 of fp32 (docs/speed.md: its speed and its effect on the experiments and
//   on coarse recall). Distances (DTW) always stay fp32.
// The best path the CPU supports is used unless the environment variable MOCAPDB_SCORER_ISA
// names another one before the first score: "avx512", "avx2" or "portable" (a path the CPU
// lacks falls back to the next one down; the test suite is run on every path the machine has,
// and the bench prints which path it measured). Both SIMD paths accumulate each cell over k in
// the same order with the same fused operations, so they give bitwise equal costs; the portable
// path rounds differently (separate multiply and add, Eigen's blocking), at the 1e-7 relative
// level. Within one process every score is computed by one path, so results are reproducible.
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

enum class Isa : int { kPortable = 0, kAvx2Fma = 1, kAvx512 = 2 };

// Columns per packed panel of b (two ymm registers of floats).
inline constexpr int kPanelCols = 16;
// Cells whose squared distance is under this share of ||a||^2 + ||b||^2 are recomputed
// directly (cancellation), so that identical rows give exactly 0.
inline constexpr float kRecomputeRatio = 1e-3f;

enum class Epilogue : int {
  kCosine = 0,        // the product times both rows' scales, clamped to [-1, 1]
  kCosineAtZero = 1,  // the same clamped to [0, 1] (AMSS: angles over 90 degrees score 0)
  kDistance = 2,      // sqrt(max(na + nb - 2ab, 0)); -1 where cancellation needs a recompute
};

// Whether this CPU (and this build) can run `isa`. Cost: a few checks.
inline bool IsaSupported(Isa isa) {
  if (isa == Isa::kPortable) return true;
#if MOCAPDB_HAVE_AVX2_KERNEL
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (isa == Isa::kAvx2Fma) return avx2;
  // avx512vl: the wavefront DP (internal/dp.h) uses masked 256-bit loads.
  return avx2 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

// The kernel path of this process: the widest path the CPU supports (kAvx512, kAvx2Fma, else
// kPortable), or the one MOCAPDB_SCORER_ISA names ("avx512", "avx2", "portable") when the CPU
// supports it, else the next one down. An unknown value is ignored. Cost: one check, once.
inline Isa IsaInUse() {
  static const Isa isa = [] {
    const char* env = std::getenv("MOCAPDB_SCORER_ISA");
    const std::string_view want = env != nullptr ? env : "";
    Isa start = Isa::kAvx512;
    if (want == "portable") start = Isa::kPortable;
    if (want == "avx2") start = Isa::kAvx2Fma;
    for (int k = static_cast<int>(start); k > 0; --k) {
      if (IsaSupported(static_cast<Isa>(k))) return static_cast<Isa>(k);
    }
    return Isa::kPortable;
  }();
  return isa;
}

inline const char* IsaName(Isa isa) {
  switch (isa) {
    case Isa::kAvx512:
      return "avx512";
    case Isa::kAvx2Fma:
      return "avx2+fma";
    case Isa::kPortable:
      break;
  }
  return "portable";
}

// Whether `isa` uses the packed panels of b (PackPanels) and rows padded to RoundUpToPanel.
inline bool IsaUsesPanels(Isa isa) { return isa != Isa::kPortable; }

inline int RoundUpToPanel(int m) { return (m + kPanelCols - 1) / kPanelCols * kPanelCols; }

// The panel layout's scalar definition (the SIMD paths pack with PackRowsAvx2, which the tests
// hold to this bit for bit). Packs the m rows of b (row stride ldb, d values each; a negative
// ldb walks rows backwards) as
// RoundUpToPanel(m) / 16 panels of d x 16 floats: out[p * d * 16 + k * 16 + c] = b[p * 16 +
// c][k], zero past row m-1.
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

// ---- row transforms of the SIMD paths (AVX2: both SIMD paths use these, so their inputs to
// the kernels are bitwise equal) ----

// Where row j of a transformed side comes from, for rows of x at stride ldx (negative: rows
// backwards): kRows x_j; kCentred x_j - mean; kDifferences x_{j+1} - x_j.
enum class RowSource : int { kRows, kCentred, kDifferences };

// Lanes [0, width) set, for the masked loads and stores of a row's last partial chunk.
__attribute__((target("avx2,fma"))) inline __m256i FirstLanesAvx2(int width) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(width), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// Up to 8 floats at p: `width` of them, the other lanes 0.
__attribute__((target("avx2,fma"))) inline __m256 LoadFirstAvx2(const float* p, int width,
                                                                __m256i mask) {
  return width == 8 ? _mm256_loadu_ps(p) : _mm256_maskload_ps(p, mask);
}

// Values k0 .. k0+7 of row j of the source (lanes past width are 0).
__attribute__((target("avx2,fma"))) inline __m256 SourceChunkAvx2(RowSource source, const float* x,
                                                                  long ldx, const float* mean,
                                                                  int j, int k0, int width,
                                                                  __m256i mask) {
  const float* row = x + static_cast<long>(j) * ldx + k0;
  const __m256 v = LoadFirstAvx2(row, width, mask);
  if (source == RowSource::kCentred) {
    return _mm256_sub_ps(v, LoadFirstAvx2(mean + k0, width, mask));
  }
  if (source == RowSource::kDifferences) {
    return _mm256_sub_ps(LoadFirstAvx2(row + ldx, width, mask), v);
  }
  return v;
}

// In place: r[k] becomes the column k of the 8 x 8 block whose rows were r[0..7].
__attribute__((target("avx2,fma"))) inline void Transpose8x8Avx2(__m256 r[8]) {
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
  const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
  const __m256 s0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 s6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0));
  const __m256 s7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
  r[0] = _mm256_permute2f128_ps(s0, s4, 0x20);
  r[1] = _mm256_permute2f128_ps(s1, s5, 0x20);
  r[2] = _mm256_permute2f128_ps(s2, s6, 0x20);
  r[3] = _mm256_permute2f128_ps(s3, s7, 0x20);
  r[4] = _mm256_permute2f128_ps(s0, s4, 0x31);
  r[5] = _mm256_permute2f128_ps(s1, s5, 0x31);
  r[6] = _mm256_permute2f128_ps(s2, s6, 0x31);
  r[7] = _mm256_permute2f128_ps(s3, s7, 0x31);
}

// PackPanels of the m rows `source` derives from x (d values each), 8 rows by 8 values at a
// time through an 8 x 8 transpose; with `sq` not null also sq[j] = the squared norm of row j
// (j < m; summed over k in order with fused multiply-adds). `mean`: d values, for kCentred.
__attribute__((target("avx2,fma"))) inline void PackRowsAvx2(RowSource source, const float* x,
                                                             int m, int d, long ldx,
                                                             const float* mean, float* out,
                                                             float* sq) {
  const int panels = RoundUpToPanel(m) / kPanelCols;
  for (int p = 0; p < panels; ++p) {
    float* panel = out + static_cast<long>(p) * d * kPanelCols;
    for (int c0 = 0; c0 < kPanelCols; c0 += 8) {
      const int j0 = p * kPanelCols + c0;
      __m256 acc = _mm256_setzero_ps();
      for (int k0 = 0; k0 < d; k0 += 8) {
        const int width = std::min(8, d - k0);
        const __m256i mask = FirstLanesAvx2(width);
        __m256 v[8];
#pragma GCC unroll 8
        for (int r = 0; r < 8; ++r) {
          v[r] = j0 + r < m ? SourceChunkAvx2(source, x, ldx, mean, j0 + r, k0, width, mask)
                            : _mm256_setzero_ps();
        }
        Transpose8x8Avx2(v);
        for (int k = 0; k < width; ++k) {
          _mm256_storeu_ps(panel + static_cast<long>(k0 + k) * kPanelCols + c0, v[k]);
          acc = _mm256_fmadd_ps(v[k], v[k], acc);
        }
      }
      if (sq != nullptr) {
        alignas(32) float sums[8];
        _mm256_store_ps(sums, acc);
        for (int r = 0; r < 8 && j0 + r < m; ++r) sq[j0 + r] = sums[r];
      }
    }
  }
}

// The n rows `source` derives from x written row-major to out (d values each, stride d), and
// sq[i] = the squared norm of row i (summed in 8 lanes with fused multiply-adds, then across
// the lanes in a fixed order).
__attribute__((target("avx2,fma"))) inline void TransformRowsAvx2(RowSource source, const float* x,
                                                                  int n, int d, long ldx,
                                                                  const float* mean, float* out,
                                                                  float* sq) {
  for (int i = 0; i < n; ++i) {
    float* dst = out + static_cast<long>(i) * d;
    __m256 acc = _mm256_setzero_ps();
    for (int k0 = 0; k0 < d; k0 += 8) {
      const int width = std::min(8, d - k0);
      const __m256i mask = FirstLanesAvx2(width);
      const __m256 v = SourceChunkAvx2(source, x, ldx, mean, i, k0, width, mask);
      if (width == 8) {
        _mm256_storeu_ps(dst + k0, v);
      } else {
        _mm256_maskstore_ps(dst + k0, mask, v);
      }
      acc = _mm256_fmadd_ps(v, v, acc);
    }
    const __m128 half = _mm_add_ps(_mm256_castps256_ps128(acc), _mm256_extractf128_ps(acc, 1));
    const __m128 pair = _mm_add_ps(half, _mm_movehl_ps(half, half));
    sq[i] = _mm_cvtss_f32(_mm_add_ss(pair, _mm_movehdup_ps(pair)));
  }
}

// In place: v[i] = 1 / sqrt(v[i]) where v[i] > 0, else 0 (the cosine scale of a row from its
// squared norm; correctly rounded square root and division, as the scalar expression).
__attribute__((target("avx2,fma"))) inline void InverseNormsAvx2(float* v, int count) {
  const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
  for (int i = 0; i < count; i += 8) {
    const int width = std::min(8, count - i);
    const __m256i mask = FirstLanesAvx2(width);
    const __m256 sq = _mm256_maskload_ps(v + i, mask);
    const __m256 positive = _mm256_cmp_ps(sq, zero, _CMP_GT_OQ);
    const __m256 inv = _mm256_div_ps(one, _mm256_sqrt_ps(_mm256_max_ps(sq, zero)));
    _mm256_maskstore_ps(v + i, mask, _mm256_and_ps(inv, positive));
  }
}

// Column sums of the rows of x (rows x d at stride ldx) added to sums (d values): four
// accumulators per chunk of 8 columns (rows i mod 4), so the adds do not wait on each other.
__attribute__((target("avx2,fma"))) inline void AddColumnSumsAvx2(const float* x, int rows, int d,
                                                                  long ldx, float* sums) {
  for (int k0 = 0; k0 < d; k0 += 8) {
    const int width = std::min(8, d - k0);
    const __m256i mask = FirstLanesAvx2(width);
    __m256 acc[4] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps(),
                     _mm256_setzero_ps()};
    const float* column = x + k0;
    int i = 0;
    for (; i + 4 <= rows; i += 4) {
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        acc[r] = _mm256_add_ps(acc[r], LoadFirstAvx2(column + (i + r) * ldx, width, mask));
      }
    }
    for (; i < rows; ++i) {
      acc[0] = _mm256_add_ps(acc[0], LoadFirstAvx2(column + i * ldx, width, mask));
    }
    const __m256 total =
        _mm256_add_ps(_mm256_add_ps(acc[0], acc[1]), _mm256_add_ps(acc[2], acc[3]));
    _mm256_maskstore_ps(sums + k0, mask, _mm256_add_ps(_mm256_maskload_ps(sums + k0, mask), total));
  }
}

#endif  // MOCAPDB_HAVE_AVX2_KERNEL

#if MOCAPDB_HAVE_AVX2_KERNEL

// R rows of a (pointers rows[r], d values each) against every panel; writes R rows of
// `padded_m` floats at out + r * ldo. a_sq[r] and b_sq[j] (padded_m entries): for kDistance the
// squared norms of the rows; for the cosines the scales of the rows (1 / norm, 0 for a zero
// row, 1 for rows already unit), applied as (a.b * a_sq[r]) * b_sq[j] before the clamp. Returns
// a bit per row: set when some cell of that row was marked -1 for a recompute (kDistance),
// else 0.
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
        const __m256 sa = _mm256_set1_ps(a_sq[r]);
        const __m256 c0 = _mm256_mul_ps(_mm256_mul_ps(acc0[r], sa), _mm256_loadu_ps(b_sq + j0));
        const __m256 c1 = _mm256_mul_ps(_mm256_mul_ps(acc1[r], sa), _mm256_loadu_ps(b_sq + j0 + 8));
        _mm256_storeu_ps(dst, _mm256_min_ps(_mm256_max_ps(c0, lo), one));
        _mm256_storeu_ps(dst + 8, _mm256_min_ps(_mm256_max_ps(c1, lo), one));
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

// The AVX-512 form of RowsTimesPanelsAvx2: R rows of a against P panels at a time (R x 16P
// cells in R * P zmm accumulators), then single panels for the rest. Same contract and, cell
// by cell, the same operations in the same order (so the same bits).
// The cosine epilogue of R x P zmm accumulators: (acc * a_scale[r]) * b_scale[16p + c],
// clamped as E says, stored at out + r * ldo + 16p.
template <int R, int P, Epilogue E>
__attribute__((target("avx512f"))) inline void StoreCosinesAvx512(const __m512 (&acc)[R][P],
                                                                  const float* a_scale,
                                                                  const float* b_scale, float* out,
                                                                  long ldo) {
  const __m512 lo = _mm512_set1_ps(E == Epilogue::kCosineAtZero ? 0.0f : -1.0f);
  const __m512 one = _mm512_set1_ps(1.0f);
  // Zero-masked forms with every lane set (the same instructions): GCC 12's unmasked max, min
  // and sqrt pass _mm512_undefined_ps, which -Werror=uninitialized rejects.
  constexpr __mmask16 kAll = 0xffff;
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
      const __m512 c = _mm512_mul_ps(_mm512_mul_ps(acc[r][p], _mm512_set1_ps(a_scale[r])),
                                     _mm512_loadu_ps(b_scale + p * kPanelCols));
      _mm512_storeu_ps(out + r * ldo + p * kPanelCols,
                       _mm512_maskz_min_ps(kAll, _mm512_maskz_max_ps(kAll, c, lo), one));
    }
  }
}

template <int R, int P, Epilogue E>
__attribute__((target("avx512f"))) inline void PanelsAvx512(const float* const* rows, int d,
                                                            const float* panel, const float* a_sq,
                                                            const float* b_sq, float* out, long ldo,
                                                            unsigned& flagged) {
  __m512 acc[R][P];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) acc[r][p] = _mm512_setzero_ps();
  }
  const long panel_floats = static_cast<long>(d) * kPanelCols;
  for (int k = 0; k < d; ++k) {
    __m512 bv[P];
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) bv[p] = _mm512_loadu_ps(panel + p * panel_floats + k * kPanelCols);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512 av = _mm512_set1_ps(rows[r][k]);
#pragma GCC unroll 4
      for (int p = 0; p < P; ++p) acc[r][p] = _mm512_fmadd_ps(av, bv[p], acc[r][p]);
    }
  }
  if constexpr (E != Epilogue::kDistance) {
    StoreCosinesAvx512<R, P, E>(acc, a_sq, b_sq, out, ldo);
    return;
  }
  constexpr __mmask16 kAll = 0xffff;  // zero-masked forms, as in StoreCosinesAvx512
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
      float* dst = out + r * ldo + p * kPanelCols;
      const __m512 na = _mm512_set1_ps(a_sq[r]);
      const __m512 sum = _mm512_add_ps(na, _mm512_loadu_ps(b_sq + p * kPanelCols));
      const __m512 sq = _mm512_sub_ps(sum, _mm512_mul_ps(_mm512_set1_ps(2.0f), acc[r][p]));
      const __mmask16 ok =
          _mm512_cmp_ps_mask(sq, _mm512_mul_ps(_mm512_set1_ps(kRecomputeRatio), sum), _CMP_GT_OQ);
      const __m512 dist =
          _mm512_maskz_sqrt_ps(kAll, _mm512_maskz_max_ps(kAll, sq, _mm512_setzero_ps()));
      _mm512_storeu_ps(dst, _mm512_mask_blend_ps(ok, _mm512_set1_ps(-1.0f), dist));
      flagged |= (ok != 0xffff ? 1u : 0u) << r;
    }
  }
}

template <int R, Epilogue E>
__attribute__((target("avx512f"))) inline unsigned RowsTimesPanelsAvx512(
    const float* const* rows, int d, const float* panels, int padded_m, const float* a_sq,
    const float* b_sq, float* out, long ldo) {
  unsigned flagged = 0;
  constexpr int kPair = 2 * kPanelCols;
  int j0 = 0;
  for (; j0 + kPair <= padded_m; j0 += kPair) {
    PanelsAvx512<R, 2, E>(rows, d, panels + static_cast<long>(j0) * d, a_sq, b_sq + j0, out + j0,
                          ldo, flagged);
  }
  for (; j0 < padded_m; j0 += kPanelCols) {
    PanelsAvx512<R, 1, E>(rows, d, panels + static_cast<long>(j0) * d, a_sq, b_sq + j0, out + j0,
                          ldo, flagged);
  }
  return flagged;
}

// BlockAvx2's contract on the AVX-512 kernel.
template <Epilogue E>
__attribute__((target("avx512f"))) inline unsigned BlockAvx512(const float* const* rows, int count,
                                                               int d, const float* panels,
                                                               int padded_m, const float* a_sq,
                                                               const float* b_sq, float* out,
                                                               long ldo) {
  unsigned flagged = 0;
  int r = 0;
  for (; r + 4 <= count; r += 4) {
    flagged |= RowsTimesPanelsAvx512<4, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq,
                                           out + r * ldo, ldo)
               << r;
  }
  for (; r + 2 <= count; r += 2) {
    flagged |= RowsTimesPanelsAvx512<2, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq,
                                           out + r * ldo, ldo)
               << r;
  }
  for (; r < count; ++r) {
    flagged |= RowsTimesPanelsAvx512<1, E>(rows + r, d, panels, padded_m, a_sq + r, b_sq,
                                           out + r * ldo, ldo)
               << r;
  }
  return flagged;
}

// The block on the SIMD path `isa` (kAvx512 or kAvx2Fma).
template <Epilogue E>
inline unsigned BlockSimd(Isa isa, const float* const* rows, int count, int d, const float* panels,
                          int padded_m, const float* a_sq, const float* b_sq, float* out,
                          long ldo) {
  if (isa == Isa::kAvx512) {
    return BlockAvx512<E>(rows, count, d, panels, padded_m, a_sq, b_sq, out, ldo);
  }
  return BlockAvx2<E>(rows, count, d, panels, padded_m, a_sq, b_sq, out, ldo);
}

// ---- bf16 cosine products (an explicit option: BfloatCosinesInUse) ----
// The rows of a and the panels of b rounded to bfloat16 (8 significant bits, round to nearest
// even) and multiplied in pairs by AVX-512 BF16's dot-product instruction with fp32
// accumulation: acc += a[2q] b[2q] + a[2q+1] b[2q+1]. The scales and the clamp of the cosine
// epilogue stay fp32. Only the cosines (A-LTK, AMSS) take this path: a Euclidean distance from
// ||a||^2 + ||b||^2 - 2ab would lose most of its digits to the rounded product.

// Whether this process multiplies cosines in bf16: MOCAPDB_SCORER_BF16=1 before the first score,
// on the AVX-512 path of a CPU with AVX512_BF16; never by default. Cost: one check, once.
inline bool BfloatCosinesInUse() {
  static const bool on = [] {
    const char* env = std::getenv("MOCAPDB_SCORER_BF16");
    if (env == nullptr || std::string_view(env) != "1" || IsaInUse() != Isa::kAvx512) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512bf16") != 0;
  }();
  return on;
}

// The bf16 bits of 16 floats (finite), rounded to nearest even, in the low half of each lane.
__attribute__((target("avx512f"))) inline __m512i BfloatBitsAvx512(__m512 v) {
  const __m512i bits = _mm512_castps_si512(v);
  const __m512i odd =
      _mm512_and_si512(_mm512_maskz_srli_epi32(0xffff, bits, 16), _mm512_set1_epi32(1));
  // Zero-masked shifts with every lane set: GCC 12's unmasked ones pass an undefined vector
  // that -Werror=maybe-uninitialized rejects (as for the min and max above).
  return _mm512_maskz_srli_epi32(
      0xffff, _mm512_add_epi32(bits, _mm512_add_epi32(odd, _mm512_set1_epi32(0x7fff))), 16);
}

// Values per pair row: (d + 1) / 2 pairs, each bf16(x[2q]) | bf16(x[2q+1]) << 16 (0 past d).
inline int BfloatPairs(int d) { return (d + 1) / 2; }

// The n rows of x (stride ldx, d values each; with `reversed` row i of the result is row n-1-i)
// as pair rows, BfloatPairs(d) 32-bit values each, at out (stride BfloatPairs(d)).
__attribute__((target("avx512f"))) inline void PairRowsAvx512(const float* x, int n, int d,
                                                              long ldx, bool reversed, float* out) {
  const int pairs = BfloatPairs(d);
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_add_epi32(even, _mm512_set1_epi32(1));
  for (int i = 0; i < n; ++i) {
    const float* row = x + static_cast<long>(reversed ? n - 1 - i : i) * ldx;
    float* dst = out + static_cast<long>(i) * pairs;
    for (int k0 = 0; k0 < d; k0 += 32) {
      const int left = d - k0;
      const __mmask16 m0 = left >= 16 ? 0xffff : static_cast<__mmask16>((1u << left) - 1);
      const __mmask16 m1 = left >= 32  ? 0xffff
                           : left > 16 ? static_cast<__mmask16>((1u << (left - 16)) - 1)
                                       : 0;
      const __m512 v0 = _mm512_maskz_loadu_ps(m0, row + k0);
      const __m512 v1 = _mm512_maskz_loadu_ps(m1, row + k0 + 16);
      const __m512i lo = BfloatBitsAvx512(_mm512_permutex2var_ps(v0, even, v1));
      const __m512i hi = BfloatBitsAvx512(_mm512_permutex2var_ps(v0, odd, v1));
      const int count = std::min(16, pairs - k0 / 2);
      _mm512_mask_storeu_epi32(dst + k0 / 2, static_cast<__mmask16>((1u << count) - 1),
                               _mm512_or_si512(lo, _mm512_maskz_slli_epi32(0xffff, hi, 16)));
    }
  }
}

// The fp32 panels (PackPanels' layout, padded_m columns) as pair panels: panel p holds, for
// pair q, 16 lanes bf16(panel[2q][c]) | bf16(panel[2q+1][c]) << 16 at out + (p * pairs + q) *
// 16.
__attribute__((target("avx512f"))) inline void PairPanelsAvx512(const float* panels, int padded_m,
                                                                int d, float* out) {
  const int pairs = BfloatPairs(d);
  for (int p = 0; p < padded_m / kPanelCols; ++p) {
    const float* panel = panels + static_cast<long>(p) * d * kPanelCols;
    float* dst = out + static_cast<long>(p) * pairs * kPanelCols;
    for (int q = 0; q < pairs; ++q) {
      const __m512i lo = BfloatBitsAvx512(_mm512_loadu_ps(panel + 2 * q * kPanelCols));
      const __m512i hi = 2 * q + 1 < d
                             ? BfloatBitsAvx512(_mm512_loadu_ps(panel + (2 * q + 1) * kPanelCols))
                             : _mm512_setzero_si512();
      _mm512_storeu_si512(dst + q * kPanelCols,
                          _mm512_or_si512(lo, _mm512_maskz_slli_epi32(0xffff, hi, 16)));
    }
  }
}

// PanelsAvx512's cosine epilogues over pair rows and pair panels.
template <int R, int P, Epilogue E>
__attribute__((target("avx512f,avx512bf16"))) inline void PanelsBf16Avx512(
    const float* const* rows, int pairs, const float* panel, const float* a_scale,
    const float* b_scale, float* out, long ldo) {
  static_assert(E != Epilogue::kDistance, "bf16 products serve the cosines only");
  __m512 acc[R][P];
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) acc[r][p] = _mm512_setzero_ps();
  }
  const long panel_floats = static_cast<long>(pairs) * kPanelCols;
  for (int q = 0; q < pairs; ++q) {
    __m512i bv[P];
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
      bv[p] = _mm512_loadu_si512(panel + p * panel_floats + q * kPanelCols);
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512i av = _mm512_set1_epi32(*reinterpret_cast<const int*>(rows[r] + q));
#pragma GCC unroll 4
      for (int p = 0; p < P; ++p) {
        acc[r][p] = _mm512_dpbf16_ps(acc[r][p], (__m512bh)av, (__m512bh)bv[p]);
      }
    }
  }
  StoreCosinesAvx512<R, P, E>(acc, a_scale, b_scale, out, ldo);
}

// R pair rows against every pair panel (two panels at a time, then one).
template <int R, Epilogue E>
__attribute__((target("avx512f,avx512bf16"))) inline void RowsTimesPairPanelsAvx512(
    const float* const* rows, int pairs, const float* pair_panels, int padded_m,
    const float* a_scale, const float* b_scale, float* out, long ldo) {
  const long pair_panel = static_cast<long>(pairs) * kPanelCols;
  int j0 = 0;
  for (; j0 + 2 * kPanelCols <= padded_m; j0 += 2 * kPanelCols) {
    PanelsBf16Avx512<R, 2, E>(rows, pairs, pair_panels + (j0 / kPanelCols) * pair_panel, a_scale,
                              b_scale + j0, out + j0, ldo);
  }
  for (; j0 < padded_m; j0 += kPanelCols) {
    PanelsBf16Avx512<R, 1, E>(rows, pairs, pair_panels + (j0 / kPanelCols) * pair_panel, a_scale,
                              b_scale + j0, out + j0, ldo);
  }
}

// BlockSimd's cosine contract on pair rows (rows[r]: BfloatPairs(d) values) and pair panels.
template <Epilogue E>
__attribute__((target("avx512f,avx512bf16"))) inline void BlockBf16Avx512(
    const float* const* rows, int count, int d, const float* pair_panels, int padded_m,
    const float* a_scale, const float* b_scale, float* out, long ldo) {
  const int pairs = BfloatPairs(d);
  int r = 0;
  for (; r + 4 <= count; r += 4) {
    RowsTimesPairPanelsAvx512<4, E>(rows + r, pairs, pair_panels, padded_m, a_scale + r, b_scale,
                                    out + r * ldo, ldo);
  }
  for (; r + 2 <= count; r += 2) {
    RowsTimesPairPanelsAvx512<2, E>(rows + r, pairs, pair_panels, padded_m, a_scale + r, b_scale,
                                    out + r * ldo, ldo);
  }
  for (; r < count; ++r) {
    RowsTimesPairPanelsAvx512<1, E>(rows + r, pairs, pair_panels, padded_m, a_scale + r, b_scale,
                                    out + r * ldo, ldo);
  }
}
#endif  // MOCAPDB_HAVE_AVX2_KERNEL

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_COST_KERNELS_H_
