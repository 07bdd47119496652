// Tests for engine/similarity_bounds.h: the A-LTK and AMSS upper bounds on hand-checked inputs
// (where they are tight) and never below the scorers' scores on generated ones; and
// DtwQueryBounds (engine/dtw_lower_bounds.h) against LB_Kim, LB_Keogh and DTW.
#include "engine/similarity_bounds.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/dtw_lower_bounds.h"
#include "engine/scorer.h"
#include "tests/engine/reference_scorers.h"

namespace mocapdb::engine {
namespace {

namespace ref = reference;

// Rows around `centre` (a cluster): centre + noise, some rows zero.
FeatureSequence Clustered(std::mt19937& rng, int n, const Eigen::RowVectorXf& centre, float noise) {
  std::normal_distribution<float> jitter(0.0f, noise);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  FeatureMatrix rows(n, centre.size());
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < centre.size(); ++d) rows(i, d) = centre(d) + jitter(rng);
    if (unit(rng) < 0.05) rows.row(i).setZero();
  }
  return MakeSequence(std::move(rows), 30.0);
}

// A bound at `exact` up to its rounding margin: the cosines are rounded up and the caps' radii
// widened by 2e-5 (similarity_bounds.cc), which near a radius of 0 widens it by
// sqrt(2 * 2e-5) = 0.0063 rad.
void ExpectTight(double bound, double exact) {
  EXPECT_GE(bound, exact - 1e-7);
  EXPECT_LE(bound, exact + 0.0075);
}

TEST(SimilarityBoundsTest, HandCheckedAltkIsTightOnConstantRows) {
  // Query rows all (1, 0), candidate rows all (1, 1): every cosine is 1/sqrt(2), and the caps
  // have radius 0, so the bound is exactly the score.
  FeatureSequence q = ref::SequenceOf({{1, 0}, {2, 0}, {3, 0}});
  FeatureSequence c = ref::SequenceOf({{1, 1}, {2, 2}});
  const SimilarityBounds bounds(Measure::kAltk, q, AmssForm::kUnconstrained);
  ExpectTight(bounds.UpperBound(c), 1 / std::sqrt(2.0));
  EXPECT_NEAR(ScoreSequences(Measure::kAltk, q, c, {}).score, 1 / std::sqrt(2.0), 1e-6);
  // Orthogonal rows: cosine 0 everywhere, bound 0; opposite rows: cosine -1, bound floored at 0.
  ExpectTight(bounds.UpperBound(ref::SequenceOf({{0, 1}, {0, 2}})), 0.0);
  EXPECT_EQ(bounds.UpperBound(ref::SequenceOf({{-1, 0}})), 0.0);
  EXPECT_EQ(bounds.UpperBound(FeatureSequence{}), 0.0);  // empty: the score is exactly 0
}

TEST(SimilarityBoundsTest, HandCheckedAltkCap) {
  // Candidate rows at +-30 degrees from the x axis: cap centre (1, 0), radius 30 degrees. A query
  // row at 90 degrees is within 60 degrees of the nearest row (cos 60 = 0.5, attained).
  const float s = static_cast<float>(std::sin(M_PI / 6));
  const float co = static_cast<float>(std::cos(M_PI / 6));
  FeatureSequence c = ref::SequenceOf({{co, s}, {co, -s}});
  FeatureSequence q = ref::SequenceOf({{0, 1}});
  const SimilarityBounds bounds(Measure::kAltk, q, AmssForm::kUnconstrained);
  ExpectTight(bounds.UpperBound(c), 0.5);
  EXPECT_NEAR(ScoreSequences(Measure::kAltk, q, c, {}).score, 0.5, 1e-6);
}

TEST(SimilarityBoundsTest, HandCheckedAmssUnconstrainedAverage) {
  // Query differences: (1, 0) then (0, 1); candidate differences all (1, 0) (3 of them). Row
  // bounds U = (1, 0); the column side (query cap centre at 45 degrees, radius 45) gives 1 for
  // every column. Rows: (1 + 0 + (3 - 1) * 1) / (2 + 3 - 1) = 0.75. The best path: row 0 along
  // all three columns (s = 1) then row 1 at the last column (s = 0): 3 / 4 = 0.75, tight.
  FeatureSequence q = ref::SequenceOf({{0, 0}, {1, 0}, {1, 1}});
  FeatureSequence c = ref::SequenceOf({{0, 0}, {1, 0}, {2, 0}, {3, 0}});
  const SimilarityBounds bounds(Measure::kAmss, q, AmssForm::kUnconstrained);
  ExpectTight(bounds.UpperBound(c), 0.75);
  EXPECT_NEAR(ScoreSequences(Measure::kAmss, q, c, {}).score, 0.75, 1e-6);
  // The slope-limited form takes the maximum only.
  const SimilarityBounds slope(Measure::kAmss, q, AmssForm::kSlopeLimited);
  EXPECT_EQ(slope.UpperBound(c), 1.0);
  // One row: no differences, the score is exactly 0 and so is the bound.
  EXPECT_EQ(bounds.UpperBound(ref::SequenceOf({{1, 2}})), 0.0);
}

TEST(SimilarityBoundsTest, NeverBelowTheScoreOnGeneratedInputs) {
  std::mt19937 rng(23);
  std::uniform_int_distribution<int> len(1, 24), dims(1, 6);
  std::normal_distribution<float> centre_value(0.0f, 1.0f);
  std::uniform_real_distribution<float> noise(0.05f, 1.5f);
  int tight = 0;  // pairs whose bound is under 0.9: the bound is not trivially 1
  for (int t = 0; t < 600; ++t) {
    const int d = dims(rng);
    Eigen::RowVectorXf cq(d), cc(d);
    for (int k = 0; k < d; ++k) cq(k) = 3 * centre_value(rng), cc(k) = 3 * centre_value(rng);
    FeatureSequence q = t % 3 == 0 ? ref::RandomSequence(rng, len(rng), d)
                                   : Clustered(rng, len(rng), cq, noise(rng));
    FeatureSequence c = t % 3 == 0 ? ref::RandomSequence(rng, len(rng), d)
                                   : Clustered(rng, len(rng), cc, noise(rng));
    for (Measure measure : {Measure::kAltk, Measure::kAmss}) {
      for (AmssForm form : {AmssForm::kUnconstrained, AmssForm::kSlopeLimited}) {
        if (measure == Measure::kAltk && form == AmssForm::kSlopeLimited) continue;
        ScoreOptions options;
        options.amss.form = form;
        const double score = ScoreSequences(measure, q, c, options).score;
        const double bound = SimilarityBounds(measure, q, form).UpperBound(c);
        ASSERT_GE(bound + 1e-6, score) << t << " " << MeasureName(measure);
        tight += bound < 0.9 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(tight, 300);
}

TEST(SimilarityBoundsTest, DtwQueryBoundsIsKimOrKeoghOverTheLongestPath) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> len(1, 14), dims(1, 5), band(-1, 6);
  for (int t = 0; t < 400; ++t) {
    const int d = dims(rng);
    FeatureSequence q = ref::RandomSequence(rng, len(rng), d);
    FeatureSequence c = ref::RandomSequence(rng, len(rng), d);
    DtwOptions o;
    o.band = band(rng);
    const double cells = q.length() + c.length() - 1;
    const double expected =
        std::max(LbKim(q, c), LbKeogh(BuildEnvelope(q, c.length(), o.band), c)) / cells;
    const double lb = DtwQueryBounds(q, o.band).LowerBound(c);
    ASSERT_NEAR(lb, expected, 1e-5 * (1 + expected)) << t;  // the box in float
    ASSERT_LE(lb, -DtwScore(q, c, o).score * (1 + 1e-5) + 1e-6) << t;
  }
  EXPECT_EQ(DtwQueryBounds(FeatureSequence{}, -1).LowerBound(ref::SequenceOf({{1}})), 0.0);
}

}  // namespace
}  // namespace mocapdb::engine
