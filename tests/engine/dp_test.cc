// Tests for engine/internal/dp.h: the score-only counted form (cell counts carried in O(m)) gives
// the same value, cell count and end column as the step-code form walked back, in every mode
// (min/max, the three borders, both ends, bands, ties), and the scorers switch to it for large
// pairs without changing their results.
#include "engine/internal/dp.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/altk.h"
#include "engine/dtw.h"
#include "engine/feature_sequence.h"
#include "engine/internal/local_cost.h"

namespace mocapdb::engine {
namespace {

using internal::Border;
using internal::DpResult;
using internal::DpSpec;
using internal::End;
using internal::MatrixRows;
using internal::RowMatrixF;

// Costs drawn from a few levels, so that ties between predecessors are frequent.
RowMatrixF TiedCosts(int n, int m, std::mt19937& rng) {
  std::uniform_int_distribution<int> level(0, 3);
  RowMatrixF c(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) c(i, j) = 0.5f * level(rng);
  return c;
}

template <bool kMax, bool kCounted>
DpResult RunForm(const RowMatrixF& c, const DpSpec& spec) {
  MatrixRows rows(c);
  return internal::RunDpImpl<kMax, kCounted>(int(c.rows()), int(c.cols()), spec, rows);
}

TEST(DpTest, CountedFormEqualsWalkBackInEveryMode) {
  std::mt19937 rng(7);
  int compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + int(rng() % 9), m = 1 + int(rng() % 9);
    const RowMatrixF c = TiedCosts(n, m, rng);
    DpSpec spec;
    spec.border = static_cast<Border>(trial % 3);
    spec.end = static_cast<End>((trial / 3) % 2);
    spec.band = (trial / 6) % 2 == 0 ? -1 : int(rng() % 3) + std::abs(n - m);
    spec.offset = (trial / 12) % 2 == 0 ? 0.0 : 0.75;
    const bool maximize = trial % 5 < 2;
    const DpResult steps =
        maximize ? RunForm<true, false>(c, spec) : RunForm<false, false>(c, spec);
    const DpResult counted =
        maximize ? RunForm<true, true>(c, spec) : RunForm<false, true>(c, spec);
    SCOPED_TRACE(testing::Message() << "trial " << trial << " n " << n << " m " << m);
    ASSERT_EQ(steps.reachable, counted.reachable);
    if (!steps.reachable) continue;
    EXPECT_DOUBLE_EQ(steps.value, counted.value);
    EXPECT_EQ(steps.cells, counted.cells);
    EXPECT_EQ(steps.end_col, counted.end_col);
    EXPECT_TRUE(counted.path.empty());
    ++compared;
  }
  EXPECT_GT(compared, 250);  // most specs are reachable
}

#if MOCAPDB_HAVE_AVX2_KERNEL
// The AVX-512 wavefront (RunDpWave) against the scalar step-code form, on every mode it serves
// (unbanded: both directions, the three borders, both ends, offsets, abandoning), on shapes of
// one strip and several (n up to 3 strips of 32, partial last strips), with tied costs: the
// same value bit for bit, the same end column, and the same path cell by cell.
TEST(DpTest, WavefrontEqualsScalarCellByCell) {
  if (!internal::IsaSupported(internal::Isa::kAvx512)) GTEST_SKIP() << "no AVX-512 here";
  std::mt19937 rng(11);
  int compared = 0, abandoned = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + int(rng() % (trial % 4 == 0 ? 100 : 40));
    const int m = 1 + int(rng() % (trial % 3 == 0 ? 90 : 40));
    const RowMatrixF c = TiedCosts(n, m, rng);
    DpSpec spec;
    spec.border = static_cast<Border>(trial % 3);
    spec.end = static_cast<End>((trial / 3) % 2);
    spec.offset = (trial / 6) % 2 == 0 ? 0.0 : 0.75;
    spec.want_path = (trial / 12) % 2 == 0;
    const bool maximize = trial % 5 < 2;
    if (!maximize && trial % 3 == 0) spec.abandon_above = 0.04 * n * (1 + trial % 4);
    MatrixRows rows_a(c), rows_b(c);
    const DpResult scalar = maximize ? internal::RunDpImpl<true, false>(n, m, spec, rows_a)
                                     : internal::RunDpImpl<false, false>(n, m, spec, rows_a);
    const DpResult wave = maximize ? internal::RunDpWave<true>(n, m, spec, rows_b)
                                   : internal::RunDpWave<false>(n, m, spec, rows_b);
    SCOPED_TRACE(testing::Message() << "trial " << trial << " n " << n << " m " << m);
    ASSERT_EQ(scalar.abandoned, wave.abandoned);
    ASSERT_EQ(scalar.reachable, wave.reachable);
    abandoned += scalar.abandoned ? 1 : 0;
    if (!scalar.reachable) continue;
    EXPECT_EQ(scalar.value, wave.value);  // bitwise: the same operations in the same order
    EXPECT_EQ(scalar.cells, wave.cells);
    EXPECT_EQ(scalar.end_col, wave.end_col);
    EXPECT_EQ(scalar.path, wave.path);
    ++compared;
  }
  EXPECT_GT(compared, 300);
  EXPECT_GT(abandoned, 10);
  EXPECT_LT(abandoned, 100);
}
#endif  // MOCAPDB_HAVE_AVX2_KERNEL

// 2 x 3, all costs 1, minimising from the origin: (0,0) (0,1) (1,2) is one of the cheapest paths
// (3 cells, sum 3); the diagonal wins ties, so the walk back from (1,2) takes (0,1) then (0,0).
TEST(DpTest, CountedFormHandComputed) {
  RowMatrixF c = RowMatrixF::Ones(2, 3);
  DpSpec spec;
  const DpResult r = RunForm<false, true>(c, spec);
  EXPECT_DOUBLE_EQ(r.value, 3.0);
  EXPECT_EQ(r.cells, 3);
  EXPECT_EQ(r.end_col, 2);
}

TEST(DpTest, CountedFormHonoursEarlyAbandoning) {
  RowMatrixF c = RowMatrixF::Constant(6, 6, 2.0f);
  DpSpec spec;
  spec.abandon_above = 5.0;  // row 2 already costs at least 6
  const DpResult r = RunForm<false, true>(c, spec);
  EXPECT_TRUE(r.abandoned);
  EXPECT_FALSE(r.reachable);
}

// Pairs above the 4 MiB step buffer run the counted form when only the score is wanted; the
// path request runs the step codes. Both must agree on the score and the cell count.
TEST(DpTest, LargeScoreOnlyPairsAgreeWithPathRuns) {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 1.f);
  const int n = 2100, m = 2050, dims = 3;
  ASSERT_GT(size_t(n) * m, internal::kMaxKeptStepBytes);
  FeatureMatrix x(n, dims), y(m, dims);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < dims; ++d) x(i, d) = noise(rng) + 0.01f * i;
  for (int j = 0; j < m; ++j)
    for (int d = 0; d < dims; ++d) y(j, d) = noise(rng) + 0.01f * j;
  const FeatureSequence a = MakeSequence(x, 30), b = MakeSequence(y, 30);
  DtwOptions dtw_path;
  dtw_path.want_path = true;
  const MatchScore dtw_score_only = DtwScore(a, b, DtwOptions{});
  const MatchScore dtw_with_path = DtwScore(a, b, dtw_path);
  EXPECT_DOUBLE_EQ(dtw_score_only.raw_score, dtw_with_path.raw_score);
  EXPECT_EQ(dtw_score_only.path_cells, dtw_with_path.path_cells);
  EXPECT_EQ(dtw_with_path.path_cells, int(dtw_with_path.path.size()));
  AltkOptions altk_path;
  altk_path.want_path = true;
  const MatchScore altk_score_only = AltkScore(a, b, AltkOptions{});
  const MatchScore altk_with_path = AltkScore(a, b, altk_path);
  EXPECT_DOUBLE_EQ(altk_score_only.raw_score, altk_with_path.raw_score);
  EXPECT_EQ(altk_score_only.path_cells, altk_with_path.path_cells);
  EXPECT_DOUBLE_EQ(altk_score_only.score, altk_with_path.score);
}

}  // namespace
}  // namespace mocapdb::engine
