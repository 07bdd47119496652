// Tests for engine/amss_subsequence.h: the estimate by hand on tiny inputs (one and two passes,
// a good first lambda, a query longer than the motion, empty inputs), against a brute force of
// the mean criterion over every path length, and equal to PartialMatch's AMSS score when the
// sketch keeps every dimension (identity axes).
#include "engine/amss_subsequence.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "engine/partial.h"

namespace mocapdb::engine {
namespace {

// The default first lambda (0.8) is subtracted in float by the DP: results within rounding.
constexpr double kRounding = 1e-6;

AmssSketchMatrix Rows(std::initializer_list<std::initializer_list<float>> rows) {
  AmssSketchMatrix m(static_cast<Eigen::Index>(rows.size()),
                     static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& row : rows) {
    Eigen::Index k = 0;
    for (float v : row) m(i, k++) = v;
    ++i;
  }
  return m;
}

// Unit rows of a random walk's differences, as AmssSketch makes them with identity axes.
FeatureSequence Walk(std::mt19937& rng, int n, int dims) {
  std::normal_distribution<float> step(0.0f, 1.0f);
  FeatureMatrix rows(n, dims);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dims; ++d) rows(i, d) = (i > 0 ? rows(i - 1, d) : 0.0f) + step(rng);
  }
  return MakeSequence(std::move(rows), 30.0);
}

// The criterion written out plainly: the best sum of clamped cosines of every path of exactly L
// cells (rows 0..n-1 of a, free start and end columns of b), then the best mean over L.
double BruteForceMean(const AmssSketchMatrix& a, const AmssSketchMatrix& b) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.rows()), most = n + m;
  const double none = -std::numeric_limits<double>::infinity();
  // best[i][j][l]: the best sum of a path ending at (i, j) with l cells.
  std::vector<std::vector<std::vector<double>>> best(
      n, std::vector<std::vector<double>>(m, std::vector<double>(most + 1, none)));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const double s = std::clamp(static_cast<double>(a.row(i).dot(b.row(j))), 0.0, 1.0);
      if (i == 0) best[i][j][1] = s;  // a path may start on any column of row 0
      for (int l = 2; l <= most; ++l) {
        double from = none;
        if (i > 0 && j > 0) from = std::max(from, best[i - 1][j - 1][l - 1]);
        if (i > 0) from = std::max(from, best[i - 1][j][l - 1]);
        if (j > 0) from = std::max(from, best[i][j - 1][l - 1]);
        if (from > none) best[i][j][l] = s + from;
      }
    }
  }
  double mean = 0.0;
  for (int j = 0; j < m; ++j) {
    for (int l = 1; l <= most; ++l) {
      if (best[n - 1][j][l] > none) mean = std::max(mean, best[n - 1][j][l] / l);
    }
  }
  return mean;
}

// One query row (1, 0) against motion rows of cosines 1, 0.5, 0.5, 0.5, 0. Pass 1 (lambda = the
// least cell, 0) maximises the plain sum: the first four cells, 2.5 / 4 = 0.625. Pass 2 (lambda
// 0.625: cells 0.375, -0.125 x 3, -0.625) keeps the first cell alone: mean 1. Pass 3 gains
// nothing and stops.
TEST(AmssSubsequenceEstimateTest, HandComputedPasses) {
  const float h = std::sqrt(0.75f);
  const AmssSketchMatrix q = Rows({{1, 0}});
  const AmssSketchMatrix c = Rows({{1, 0}, {0.5f, h}, {0.5f, h}, {0.5f, h}, {0, 1}});
  AmssSubsequenceOptions options;
  options.initial_lambda = -1;  // the least cell, as PartialMatch starts
  options.passes = 1;
  EXPECT_DOUBLE_EQ(AmssSubsequenceEstimate(q, c, options), 0.625);
  options.passes = 2;
  EXPECT_DOUBLE_EQ(AmssSubsequenceEstimate(q, c, options), 1.0);
  options.passes = kMaxDinkelbachPasses;
  EXPECT_DOUBLE_EQ(AmssSubsequenceEstimate(q, c, options), 1.0);
  // A first lambda of 0.9 (cells 0.1, -0.4 x 3, -0.9) reaches the optimum in one pass.
  options.passes = 1;
  options.initial_lambda = 0.9;  // (the DP subtracts it in float: 1 - 0.9f is not 0.1)
  EXPECT_NEAR(AmssSubsequenceEstimate(q, c, options), 1.0, 1e-6);
  // Passes below 1 count as 1.
  options.passes = 0;
  options.initial_lambda = -1;
  EXPECT_DOUBLE_EQ(AmssSubsequenceEstimate(q, c, options), 0.625);
}

// Two query rows (1, 0), (0, 1) against (0, 1), (1, 0), (0, 1): cells [0 1 0; 1 0 1]; the best
// path is (0, 1) -> (1, 2), two cells of 1; a negative cosine scores 0, not less.
TEST(AmssSubsequenceEstimateTest, HandComputedSegmentAndClamp) {
  const AmssSketchMatrix q = Rows({{1, 0}, {0, 1}});
  EXPECT_NEAR(AmssSubsequenceEstimate(q, Rows({{0, 1}, {1, 0}, {0, 1}}), {}), 1.0, kRounding);
  // (-1, 0) against (1, 0): cosine -1, clamped to 0; the second row matches: mean 1 / 2.
  EXPECT_NEAR(AmssSubsequenceEstimate(Rows({{-1, 0}, {0, 1}}), Rows({{1, 0}, {0, 1}}), {}), 0.5,
              kRounding);
}

// Thinning by 2 sums pairs of rows: (1, 0), (0, 1) and (0, 1), (1, 0) both become the diagonal,
// so the order inside a pair is lost (1 instead of stride 1's 0.5: cells [0 1; 1 0], the best
// path over both rows takes one 1 and one 0). A last run may be shorter: (0, 1), (1, 0), (1, 0)
// gives the diagonal and (1, 0): the best path takes the diagonal alone.
TEST(AmssSubsequenceEstimateTest, StrideSumsRunsOfRows) {
  const AmssSketchMatrix q = Rows({{1, 0}, {0, 1}});
  const AmssSketchMatrix c = Rows({{0, 1}, {1, 0}});
  EXPECT_NEAR(AmssSubsequenceEstimate(q, c, {}), 0.5, kRounding);
  AmssSubsequenceOptions thin;
  thin.stride = 2;
  EXPECT_NEAR(AmssSubsequenceEstimate(q, c, thin), 1.0, 1e-6);
  EXPECT_NEAR(AmssSubsequenceEstimate(q, Rows({{0, 1}, {1, 0}, {1, 0}}), thin), 1.0, 1e-6);
  // Against (1, 0) only (the odd row alone): cos 45 degrees.
  EXPECT_NEAR(AmssSubsequenceEstimate(q, Rows({{1, 0}}), thin), std::sqrt(0.5), 1e-6);
}

// A query with more rows than the motion is not an error here: the only paths go down one
// column. (1, 0), (0, 1), (1, 0) against (1, 0): cells 1, 0, 1 -> 2 / 3.
TEST(AmssSubsequenceEstimateTest, QueryLongerThanMotionGoesDownOneColumn) {
  const AmssSketchMatrix q = Rows({{1, 0}, {0, 1}, {1, 0}});
  EXPECT_NEAR(AmssSubsequenceEstimate(q, Rows({{1, 0}}), {}), 2.0 / 3.0, kRounding);
}

TEST(AmssSubsequenceEstimateTest, EmptyInputsScoreZero) {
  const AmssSketchMatrix none(0, 2);
  const AmssSketchMatrix some = Rows({{1, 0}, {0, 1}});
  EXPECT_EQ(AmssSubsequenceEstimate(none, some, {}), 0.0);
  EXPECT_EQ(AmssSubsequenceEstimate(some, none, {}), 0.0);
  EXPECT_EQ(AmssSubsequenceEstimate(none, none, {}), 0.0);
  // A sketch of fewer than 2 poses has no rows.
  std::mt19937 rng(3);
  const FeatureSequence one = Walk(rng, 1, 3);
  EXPECT_EQ(AmssSketch(one, FeatureMatrix::Identity(3, 3)).rows(), 0);
}

// Converged (enough passes), the estimate is the best mean over every path: a brute force over
// path lengths on small random inputs.
TEST(AmssSubsequenceEstimateTest, ConvergedEqualsTheBruteForceMean) {
  std::mt19937 rng(11);
  AmssSubsequenceOptions options;
  options.passes = kMaxDinkelbachPasses;
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + trial % 5, m = 2 + (trial * 7) % 9;
    const FeatureMatrix axes = FeatureMatrix::Identity(3, 3);
    const AmssSketchMatrix q = AmssSketch(Walk(rng, n + 1, 3), axes);
    const AmssSketchMatrix c = AmssSketch(Walk(rng, m + 1, 3), axes);
    SCOPED_TRACE(testing::Message() << "trial " << trial << ": " << n << " x " << m);
    EXPECT_NEAR(AmssSubsequenceEstimate(q, c, options), BruteForceMean(q, c), 1e-6);
  }
}

// With identity axes the sketch is the unit differences PartialMatch compares, so enough passes
// give its AMSS score; a planted copy of the query scores 1.
TEST(AmssSubsequenceEstimateTest, IdentityAxesGivePartialMatchScore) {
  std::mt19937 rng(5);
  AmssSubsequenceOptions options;
  options.passes = kMaxDinkelbachPasses;
  for (int trial = 0; trial < 10; ++trial) {
    const int dims = 2 + trial % 6;
    const FeatureSequence query = Walk(rng, 8 + trial, dims);
    FeatureSequence motion = Walk(rng, 40 + 5 * trial, dims);
    const FeatureMatrix axes = FeatureMatrix::Identity(dims, dims);
    const Result<MatchScore> exact =
        PartialMatch(Measure::kAmss, query, motion, PartialOptions{}, ScoreOptions{});
    ASSERT_TRUE(exact.ok());
    SCOPED_TRACE(testing::Message() << "trial " << trial);
    EXPECT_NEAR(AmssSubsequenceEstimate(AmssSketch(query, axes), AmssSketch(motion, axes), options),
                exact->score, 1e-5);
    // The query planted into the motion: its differences match themselves, cosine 1.
    motion.features.middleRows(10, query.length()) =
        query.features.rowwise() + (motion.features.row(9) - query.features.row(0));
    EXPECT_NEAR(AmssSubsequenceEstimate(AmssSketch(query, axes), AmssSketch(motion, axes), options),
                1.0, 1e-5);
  }
}

// Fewer passes never score above the converged estimate (each pass's mean is a real path's).
TEST(AmssSubsequenceEstimateTest, FewerPassesGiveALowerBound) {
  std::mt19937 rng(8);
  const FeatureMatrix axes = AmssSketchAxes(FrameDifferences(Walk(rng, 200, 12)), 4);
  for (int trial = 0; trial < 10; ++trial) {
    const AmssSketchMatrix q = AmssSketch(Walk(rng, 15, 12), axes);
    const AmssSketchMatrix c = AmssSketch(Walk(rng, 90, 12), axes);
    double previous = 0.0;
    for (int passes = 1; passes <= 6; ++passes) {
      AmssSubsequenceOptions options;
      options.passes = passes;
      const double estimate = AmssSubsequenceEstimate(q, c, options);
      EXPECT_GE(estimate, previous - 1e-12) << "passes " << passes;
      EXPECT_LE(estimate, 1.0);
      previous = estimate;
    }
    AmssSubsequenceOptions converged;
    converged.passes = kMaxDinkelbachPasses;
    EXPECT_NEAR(AmssSubsequenceEstimate(q, c, converged), BruteForceMean(q, c), 1e-6);
  }
}

}  // namespace
}  // namespace mocapdb::engine
