// Tests for engine/internal/cost_kernels.h: the SIMD paths the CPU supports give bitwise equal
// cost blocks (same fused operations in the same order), every path is within float rounding
// of a double-precision reference, on shapes that are and are not multiples of the panel width,
// and the path of the process is the one MOCAPDB_SCORER_ISA asks for (scripts/test.sh reruns
// the scorer suites on each path, and this test proves the rerun ran where it says).
#include "engine/internal/cost_kernels.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

namespace mocapdb::engine::internal {
namespace {

struct Inputs {
  int n = 0, m = 0, d = 0;
  std::vector<float> a, b, a_sq, b_sq, a_inv, b_inv, panels;
};

Inputs Random(int n, int m, int d, std::mt19937& rng) {
  std::normal_distribution<float> value(0.0f, 1.0f);
  Inputs in;
  in.n = n, in.m = m, in.d = d;
  in.a.resize(static_cast<size_t>(n) * d);
  in.b.resize(static_cast<size_t>(m) * d);
  for (float& x : in.a) x = value(rng);
  for (float& x : in.b) x = value(rng);
  // Row 0 of a equals row 0 of b: its distance cancels and must be flagged for a recompute.
  for (int k = 0; k < d; ++k) in.a[k] = in.b[k];
  in.a_sq.assign(n, 0.0f);
  in.b_sq.assign(RoundUpToPanel(m), 0.0f);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) in.a_sq[i] += in.a[i * d + k] * in.a[i * d + k];
  for (int j = 0; j < m; ++j)
    for (int k = 0; k < d; ++k) in.b_sq[j] += in.b[j * d + k] * in.b[j * d + k];
  // The cosine epilogue's scales: inverse norms, and 0 for the last row of b (a zero row).
  in.a_inv.resize(n);
  in.b_inv.assign(RoundUpToPanel(m), 0.0f);
  for (int i = 0; i < n; ++i) in.a_inv[i] = 1.0f / std::sqrt(in.a_sq[i]);
  for (int j = 0; j + 1 < m; ++j) in.b_inv[j] = 1.0f / std::sqrt(in.b_sq[j]);
  in.panels.resize(static_cast<size_t>(RoundUpToPanel(m)) * d);
  PackPanels(in.b.data(), m, d, d, in.panels.data());
  return in;
}

#if MOCAPDB_HAVE_AVX2_KERNEL
// The n x RoundUpToPanel(m) block of `isa` for epilogue E, and the flag bits.
template <Epilogue E>
std::vector<float> Block(Isa isa, const Inputs& in, unsigned* flagged) {
  const int stride = RoundUpToPanel(in.m);
  std::vector<float> out(static_cast<size_t>(in.n) * stride, 7.0f);
  std::vector<const float*> rows(in.n);
  for (int i = 0; i < in.n; ++i) rows[i] = in.a.data() + static_cast<size_t>(i) * in.d;
  const bool cosine = E != Epilogue::kDistance;
  *flagged = BlockSimd<E>(isa, rows.data(), in.n, in.d, in.panels.data(), stride,
                          cosine ? in.a_inv.data() : in.a_sq.data(),
                          cosine ? in.b_inv.data() : in.b_sq.data(), out.data(), stride);
  return out;
}

double Dot(const Inputs& in, int i, int j) {
  double s = 0;
  for (int k = 0; k < in.d; ++k) s += double(in.a[i * in.d + k]) * in.b[j * in.d + k];
  return s;
}

TEST(CostKernelsTest, SimdPathsAgreeBitwiseAndWithAReference) {
  std::vector<Isa> paths;
  for (Isa isa : {Isa::kAvx2Fma, Isa::kAvx512}) {
    if (IsaSupported(isa)) paths.push_back(isa);
  }
  if (paths.empty()) GTEST_SKIP() << "no SIMD path on this CPU";
  std::mt19937 rng(23);
  int compared = 0;
  for (const auto& [n, m, d] : {std::tuple{1, 1, 1},
                                {3, 15, 2},
                                {4, 16, 7},
                                {5, 17, 66},
                                {7, 31, 3},
                                {9, 32, 69},
                                {32, 33, 5},
                                {32, 48, 66},
                                {13, 183, 69},
                                {32, 95, 1}}) {
    const Inputs in = Random(n, m, d, rng);
    const int stride = RoundUpToPanel(m);
    std::vector<std::vector<float>> cos(paths.size()), dist(paths.size());
    std::vector<unsigned> flags(paths.size());
    for (size_t p = 0; p < paths.size(); ++p) {
      unsigned cos_flags = 1;
      cos[p] = Block<Epilogue::kCosine>(paths[p], in, &cos_flags);
      EXPECT_EQ(cos_flags, 0u);
      dist[p] = Block<Epilogue::kDistance>(paths[p], in, &flags[p]);
      // Row 0 holds a cancelled cell (marked -1): its flag is set.
      EXPECT_TRUE(flags[p] & 1u) << IsaName(paths[p]);
    }
    for (size_t p = 1; p < paths.size(); ++p) {
      EXPECT_EQ(std::memcmp(cos[p].data(), cos[0].data(), cos[0].size() * sizeof(float)), 0)
          << n << "x" << m << "x" << d;
      EXPECT_EQ(std::memcmp(dist[p].data(), dist[0].data(), dist[0].size() * sizeof(float)), 0)
          << n << "x" << m << "x" << d;
      EXPECT_EQ(flags[p], flags[0]);
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) {
        const double dot = Dot(in, i, j);
        // The cosine: the product scaled by both inverse norms (0 for the zero row), clamped.
        EXPECT_NEAR(cos[0][i * stride + j], std::clamp(dot * in.a_inv[i] * in.b_inv[j], -1.0, 1.0),
                    1e-5)
            << i << "," << j;
        if (j == m - 1) {
          EXPECT_EQ(cos[0][i * stride + j], 0.0f);
        }
        const float got = dist[0][i * stride + j];
        const double sum = double(in.a_sq[i]) + in.b_sq[j];
        const double sq = sum - 2 * dot;
        if (got < 0.0f) {
          EXPECT_EQ(got, -1.0f);
          EXPECT_LT(sq, 2 * kRecomputeRatio * sum + 1e-4) << i << "," << j;
        } else {
          EXPECT_NEAR(got, std::sqrt(std::max(sq, 0.0)), 3e-4 * std::sqrt(sum) + 1e-5);
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 1000);
}
// The bf16 products (an explicit option, MOCAPDB_SCORER_BF16=1): values rounded to bfloat16 to
// nearest even (bit for bit as a scalar reference), pair rows forwards and backwards, and the
// cosines within bf16 rounding of the fp32 kernel's (8 significant bits: at most 1e-2 a cell,
// 3e-3 on average) but not equal to them (the rounding is really there).
TEST(CostKernelsTest, BfloatCosinesAreTheCosinesToBfloatRounding) {
  __builtin_cpu_init();
  if (!IsaSupported(Isa::kAvx512) || !__builtin_cpu_supports("avx512bf16")) {
    GTEST_SKIP() << "no AVX512_BF16 on this CPU";
  }
  std::mt19937 rng(31);
  for (const auto& [n, m, d] :
       {std::tuple{3, 15, 1}, {5, 17, 7}, {32, 48, 66}, {13, 183, 69}, {9, 32, 33}}) {
    SCOPED_TRACE(std::to_string(n) + "x" + std::to_string(m) + "x" + std::to_string(d));
    const Inputs in = Random(n, m, d, rng);
    unsigned flags = 0;
    const std::vector<float> fp32 = Block<Epilogue::kCosine>(Isa::kAvx512, in, &flags);
    const int stride = RoundUpToPanel(m), pairs = BfloatPairs(d);
    std::vector<float> pair_panels(static_cast<size_t>(stride) * pairs), a_pairs(n * pairs);
    std::vector<float> reversed_pairs(n * pairs);
    PairPanelsAvx512(in.panels.data(), stride, d, pair_panels.data());
    PairRowsAvx512(in.a.data(), n, d, d, false, a_pairs.data());
    PairRowsAvx512(in.a.data(), n, d, d, true, reversed_pairs.data());
    // Each pair is bf16(x[2q]) | bf16(x[2q+1]) << 16, rounded as the scalar reference rounds.
    auto bf16 = [](float v) {
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      return (bits + 0x7fffu + ((bits >> 16) & 1u)) >> 16;
    };
    for (int i = 0; i < n; ++i) {
      for (int q = 0; q < pairs; ++q) {
        const float* row = in.a.data() + static_cast<size_t>(i) * d;
        const std::uint32_t want =
            bf16(row[2 * q]) | (2 * q + 1 < d ? bf16(row[2 * q + 1]) << 16 : 0u);
        std::uint32_t got, back;
        std::memcpy(&got, &a_pairs[static_cast<size_t>(i) * pairs + q], 4);
        std::memcpy(&back, &reversed_pairs[static_cast<size_t>(n - 1 - i) * pairs + q], 4);
        ASSERT_EQ(got, want) << i << "," << q;
        ASSERT_EQ(back, want) << i << "," << q;
      }
    }
    std::vector<const float*> rows(n);
    for (int i = 0; i < n; ++i) rows[i] = a_pairs.data() + static_cast<size_t>(i) * pairs;
    std::vector<float> out(static_cast<size_t>(n) * stride, 7.0f);
    BlockBf16Avx512<Epilogue::kCosine>(rows.data(), n, d, pair_panels.data(), stride,
                                       in.a_inv.data(), in.b_inv.data(), out.data(), stride);
    double total = 0;
    int differ = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) {
        const float a = out[static_cast<size_t>(i) * stride + j];
        const float b = fp32[static_cast<size_t>(i) * stride + j];
        EXPECT_NEAR(a, b, 1e-2) << i << "," << j;
        total += std::abs(a - b);
        differ += a != b;
      }
    }
    EXPECT_LT(total / (n * m), 3e-3);
    if (d > 1) {
      EXPECT_GT(differ, 0);
    }
  }
}

// The SIMD paths' row transforms: PackRowsAvx2 packs exactly what PackPanels packs of the rows
// derived in plain scalar code (x, x - mean, consecutive differences; rows forwards and
// backwards), with squared norms within float rounding; TransformRowsAvx2 writes the same rows
// row-major; InverseNormsAvx2 is the scalar 1 / sqrt bit for bit, 0 for a zero row.
TEST(CostKernelsTest, RowTransformsPackWhatPackPanelsPacks) {
  if (!IsaSupported(Isa::kAvx2Fma)) GTEST_SKIP() << "no AVX2 on this CPU";
  std::mt19937 rng(5);
  std::normal_distribution<float> value(0.0f, 3.0f);
  for (const auto& [rows, d] : {std::pair{2, 1}, {9, 7}, {17, 8}, {33, 69}, {183, 66}, {40, 13}}) {
    std::vector<float> x(static_cast<size_t>(rows) * d), mean(d);
    for (float& v : x) v = value(rng);
    for (float& v : mean) v = value(rng);
    for (const RowSource source :
         {RowSource::kRows, RowSource::kCentred, RowSource::kDifferences}) {
      for (const bool backwards : {false, true}) {
        if (backwards && source != RowSource::kRows) continue;
        SCOPED_TRACE(std::to_string(rows) + "x" + std::to_string(d) + " source " +
                     std::to_string(static_cast<int>(source)) + (backwards ? " backwards" : ""));
        const int m = source == RowSource::kDifferences ? rows - 1 : rows;
        // The rows in plain code.
        std::vector<float> plain(static_cast<size_t>(m) * d);
        std::vector<double> sq(m, 0.0);
        for (int j = 0; j < m; ++j) {
          const int src = backwards ? rows - 1 - j : j;
          for (int k = 0; k < d; ++k) {
            float v = x[static_cast<size_t>(src) * d + k];
            if (source == RowSource::kCentred) v = v - mean[k];
            if (source == RowSource::kDifferences) v = x[static_cast<size_t>(src + 1) * d + k] - v;
            plain[static_cast<size_t>(j) * d + k] = v;
            sq[j] += double(v) * v;
          }
        }
        const int stride = RoundUpToPanel(m);
        std::vector<float> want(static_cast<size_t>(stride) * d, 7.0f);
        PackPanels(plain.data(), m, d, d, want.data());
        std::vector<float> got(want.size(), -7.0f), got_sq(stride, -1.0f);
        const float* first = x.data() + (backwards ? static_cast<size_t>(rows - 1) * d : 0);
        PackRowsAvx2(source, first, m, d, backwards ? -d : d, mean.data(), got.data(),
                     got_sq.data());
        EXPECT_EQ(std::memcmp(got.data(), want.data(), want.size() * sizeof(float)), 0);
        for (int j = 0; j < m; ++j) EXPECT_NEAR(got_sq[j], sq[j], 1e-5 * sq[j] + 1e-6) << j;
        for (int j = m; j < stride; ++j) EXPECT_EQ(got_sq[j], -1.0f);  // untouched
        if (backwards) continue;
        std::vector<float> out(plain.size(), 9.0f), out_sq(m, -1.0f);
        TransformRowsAvx2(source, x.data(), m, d, d, mean.data(), out.data(), out_sq.data());
        EXPECT_EQ(out, plain);
        for (int j = 0; j < m; ++j) EXPECT_NEAR(out_sq[j], sq[j], 1e-5 * sq[j] + 1e-6) << j;
        // Column sums added to what is there.
        std::vector<float> sums(d, 1.0f);
        AddColumnSumsAvx2(x.data(), rows, d, d, sums.data());
        for (int k = 0; k < d; ++k) {
          double total = 1.0;
          for (int i = 0; i < rows; ++i) total += x[static_cast<size_t>(i) * d + k];
          EXPECT_NEAR(sums[k], total, 1e-4 * (std::abs(total) + rows)) << k;
        }
      }
    }
  }
  std::vector<float> v = {4.0f, 0.0f, 2.0f, -0.0f, 1e-30f, 9.0f, 0.5f, 3.0f, 16.0f, 7.0f, 0.0f};
  const std::vector<float> before = v;
  InverseNormsAvx2(v.data(), static_cast<int>(v.size()) - 1);  // the last one left alone
  for (size_t i = 0; i + 1 < v.size(); ++i) {
    const float want = before[i] > 0.0f ? 1.0f / std::sqrt(before[i]) : 0.0f;
    EXPECT_EQ(std::memcmp(&v[i], &want, sizeof(float)), 0) << i;
  }
  EXPECT_EQ(v.back(), before.back());
}
#endif  // MOCAPDB_HAVE_AVX2_KERNEL

TEST(CostKernelsTest, PathIsTheOneTheEnvironmentAsksFor) {
  const char* env = std::getenv("MOCAPDB_SCORER_ISA");
  const std::string_view want = env != nullptr ? env : "";
  Isa expected = Isa::kAvx512;
  if (want == "avx2") expected = Isa::kAvx2Fma;
  if (want == "portable") expected = Isa::kPortable;
  while (!IsaSupported(expected)) expected = static_cast<Isa>(static_cast<int>(expected) - 1);
  EXPECT_EQ(IsaInUse(), expected) << "MOCAPDB_SCORER_ISA=" << want << ", in use "
                                  << IsaName(IsaInUse());
  std::printf("cost-kernel path in use: %s\n", IsaName(IsaInUse()));
}

}  // namespace
}  // namespace mocapdb::engine::internal
