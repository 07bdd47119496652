// Tests for engine/amss_band.h: the sketch and its axes by hand, the banded estimate by hand,
// against AmssScore when the band covers everything, and against a plain masked DP otherwise.
#include "engine/amss_band.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "engine/amss.h"
#include "tests/engine/reference_scorers.h"

namespace mocapdb::engine {
namespace {

namespace ref = reference;

FeatureMatrix Identity(int d) { return FeatureMatrix::Identity(d, d); }

FeatureSequence RandomSeries(std::mt19937* rng, int rows, int dims) {
  std::normal_distribution<float> normal;
  FeatureMatrix m(rows, dims);
  for (int i = 0; i < rows; ++i) {
    for (int k = 0; k < dims; ++k) m(i, k) = normal(*rng);
  }
  return MakeSequence(std::move(m), 30);
}

// The band rule written out plainly: every cell, those outside the band unreachable.
double MaskedReference(const AmssSketchMatrix& a, const AmssSketchMatrix& b,
                       const AmssBandOptions& options) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.rows());
  const double slope = n > 1 ? static_cast<double>(m - 1) / (n - 1) : 0.0;
  const int half =
      std::max({options.min_half_width, static_cast<int>(options.fraction * std::max(n, m)),
                static_cast<int>(std::ceil(slope)) + 1});
  const double none = -std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> s(n, std::vector<double>(m, none));
  std::vector<std::vector<int>> cells(n, std::vector<int>(m, 0));
  for (int i = 0; i < n; ++i) {
    const int lo = i == 0 ? 0 : std::max(0, static_cast<int>(std::floor(i * slope)) - half);
    const int hi =
        i == n - 1 ? m - 1 : std::min(m - 1, static_cast<int>(std::ceil(i * slope)) + half);
    for (int j = lo; j <= hi; ++j) {
      double best = i == 0 && j == 0 ? 0.0 : none;
      int c = 0;
      if (i > 0 && j > 0 && s[i - 1][j - 1] > best) best = s[i - 1][j - 1], c = cells[i - 1][j - 1];
      if (i > 0 && s[i - 1][j] > best) best = s[i - 1][j], c = cells[i - 1][j];
      if (j > 0 && s[i][j - 1] > best) best = s[i][j - 1], c = cells[i][j - 1];
      s[i][j] = best + std::max(0.0, static_cast<double>(a.row(i).dot(b.row(j))));
      cells[i][j] = c + 1;
    }
  }
  return s[n - 1][m - 1] / cells[n - 1][m - 1];
}

TEST(AmssSketchTest, HandComputedUnitDifferences) {
  const FeatureSequence poses = ref::SequenceOf({{0, 0}, {3, 4}, {3, 4}, {6, 4}});
  const AmssSketchMatrix full = AmssSketch(poses, Identity(2));
  ASSERT_EQ(full.rows(), 3);
  EXPECT_FLOAT_EQ(full(0, 0), 0.6f);
  EXPECT_FLOAT_EQ(full(0, 1), 0.8f);
  EXPECT_EQ(full(1, 0), 0.0f);  // a zero difference stays zero
  EXPECT_EQ(full(1, 1), 0.0f);
  EXPECT_FLOAT_EQ(full(2, 0), 1.0f);
  // On the x axis only: (3), (0), (3) normalised again.
  FeatureMatrix x_axis(2, 1);
  x_axis << 1, 0;
  const AmssSketchMatrix projected = AmssSketch(poses, x_axis);
  ASSERT_EQ(projected.cols(), 1);
  EXPECT_FLOAT_EQ(projected(0, 0), 1.0f);
  EXPECT_EQ(projected(1, 0), 0.0f);
  EXPECT_FLOAT_EQ(projected(2, 0), 1.0f);
  EXPECT_EQ(AmssSketch(ref::SequenceOf({{1, 2}}), Identity(2)).rows(), 0);
}

// Second moment of (3,0), (0,1), (-3,0): diag(18, 1), so x first, then y.
TEST(AmssSketchTest, AxesByDecreasingVariance) {
  FeatureMatrix differences(3, 2);
  differences << 3, 0, 0, 1, -3, 0;
  const FeatureMatrix axes = AmssSketchAxes(differences, 2);
  ASSERT_EQ(axes.rows(), 2);
  ASSERT_EQ(axes.cols(), 2);
  EXPECT_NEAR(std::abs(axes(0, 0)), 1.0, 1e-6);
  EXPECT_NEAR(axes(1, 0), 0.0, 1e-6);
  EXPECT_NEAR(std::abs(axes(1, 1)), 1.0, 1e-6);
  EXPECT_EQ(AmssSketchAxes(differences, 5).cols(), 2);  // clamped to the dimension
  EXPECT_EQ(AmssSketchAxes(differences, 1).cols(), 1);
  // No sample: the coordinate axes.
  const FeatureMatrix none = AmssSketchAxes(FeatureMatrix(0, 3), 2);
  EXPECT_EQ(none, FeatureMatrix::Identity(3, 2));
}

// Differences q = (1,0), (0,1) and c = (1,0), (1,1)/sqrt2 (amss_test.cc's series): S(1,1) =
// 0.7071 + max(1, 1.7071, 1) over 3 cells.
TEST(AmssBandTest, HandComputedWhenTheBandHoldsEveryCell) {
  const FeatureSequence a = ref::SequenceOf({{0, 0}, {1, 0}, {1, 1}});
  const FeatureSequence b = ref::SequenceOf({{0, 0}, {1, 0}, {2, 1}});
  const double estimate =
      AmssBandEstimate(AmssSketch(a, Identity(2)), AmssSketch(b, Identity(2)), {});
  EXPECT_NEAR(estimate, (1 + std::sqrt(2.0)) / 3, 1e-6);
}

TEST(AmssBandTest, EqualsAmssScoreWhenTheBandCoversEverything) {
  std::mt19937 rng(7);
  AmssBandOptions everything;
  everything.fraction = 2;  // a half width beyond either length
  for (const auto& [n, m] : {std::pair{5, 9}, {31, 12}, {40, 40}, {2, 30}}) {
    SCOPED_TRACE(std::to_string(n) + "x" + std::to_string(m));
    const FeatureSequence a = RandomSeries(&rng, n, 6), b = RandomSeries(&rng, m, 6);
    // All six principal axes: a rotation, so every cosine is kept.
    FeatureMatrix stacked(n + m - 2, 6);
    stacked << FrameDifferences(a), FrameDifferences(b);
    const FeatureMatrix axes = AmssSketchAxes(stacked, 6);
    EXPECT_NEAR(AmssBandEstimate(AmssSketch(a, axes), AmssSketch(b, axes), everything),
                AmssScore(a, b, {}).score, 1e-5);
  }
}

TEST(AmssBandTest, NarrowBandsFollowTheMaskedDp) {
  std::mt19937 rng(11);
  bool some_band_mattered = false;
  for (int dims : {kAmssSketchDims, 3}) {  // the compiled width and the generic one
    for (const auto& [n, m] : {std::pair{60, 60}, {45, 80}, {90, 30}, {3, 50}}) {
      const FeatureSequence a = RandomSeries(&rng, n, dims), b = RandomSeries(&rng, m, dims);
      const AmssSketchMatrix sa = AmssSketch(a, Identity(dims));
      const AmssSketchMatrix sb = AmssSketch(b, Identity(dims));
      const double full = AmssScore(a, b, {}).score;
      for (double fraction : {0.02, 0.1, 0.3}) {
        for (int min_half : {1, 4}) {
          SCOPED_TRACE(std::to_string(n) + "x" + std::to_string(m) + " d " + std::to_string(dims) +
                       " band " + std::to_string(fraction));
          const AmssBandOptions options{fraction, min_half};
          const double banded = AmssBandEstimate(sa, sb, options);
          EXPECT_NEAR(banded, MaskedReference(sa, sb, options), 1e-6);
          EXPECT_GE(banded, 0.0);
          EXPECT_LE(banded, 1.0);
          some_band_mattered |= std::abs(banded - full) > 1e-4;
        }
      }
    }
  }
  EXPECT_TRUE(some_band_mattered);  // the band does leave cells out
}

TEST(AmssBandTest, NoDifferencesGiveZero) {
  const AmssSketchMatrix one = AmssSketch(ref::SequenceOf({{1, 2}}), Identity(2));
  const AmssSketchMatrix two = AmssSketch(ref::SequenceOf({{0, 0}, {1, 0}}), Identity(2));
  EXPECT_EQ(AmssBandEstimate(one, two, {}), 0.0);
  EXPECT_EQ(AmssBandEstimate(two, one, {}), 0.0);
  EXPECT_DOUBLE_EQ(AmssBandEstimate(two, two, {}), 1.0);
}

}  // namespace
}  // namespace mocapdb::engine
