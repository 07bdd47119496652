// Tests for engine/amss.h: both step patterns by hand, against the recursive reference on random
// inputs, the slope limit, the short-series edge case and the invariances.
#include "engine/amss.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/engine/reference_scorers.h"

namespace mocapdb::engine {
namespace {

using ::testing::ElementsAre;
using ::testing::Pair;
namespace ref = reference;

AmssOptions Options(AmssForm form) {
  AmssOptions o;
  o.form = form;
  o.want_path = true;
  return o;
}

// Differences q = (1,0), (0,1) and c = (1,0), (1,1): s = [[1, 0.7071], [0, 0.7071]].
FeatureSequence SeriesA() { return ref::SequenceOf({{0, 0}, {1, 0}, {1, 1}}); }
FeatureSequence SeriesB() { return ref::SequenceOf({{0, 0}, {1, 0}, {2, 1}}); }

// S(0,0) = 1, S(0,1) = 1.7071, S(1,0) = 1, S(1,1) = 0.7071 + max(1.7071, 1, 1) = 2.4142.
TEST(AmssTest, HandComputedUnconstrained) {
  FeatureSequence a = SeriesA();
  a.frames = {4, 5, 6};
  MatchScore s = AmssScore(a, SeriesB(), Options(AmssForm::kUnconstrained));
  EXPECT_NEAR(s.raw_score, 1 + std::sqrt(2.0), 1e-6);
  EXPECT_EQ(s.path_cells, 3);
  EXPECT_NEAR(s.score, (1 + std::sqrt(2.0)) / 3, 1e-6);
  // Difference i is reported at its first frame.
  EXPECT_THAT(s.path, ElementsAre(Pair(4, 0), Pair(4, 1), Pair(5, 1)));
}

// Two diagonal steps: A(2,2) = 2 s(1,1) + 2 s(2,2) = 2 + sqrt2, over N' + M' = 4.
TEST(AmssTest, HandComputedSlopeLimited2x2) {
  MatchScore s = AmssScore(SeriesA(), SeriesB(), Options(AmssForm::kSlopeLimited));
  EXPECT_NEAR(s.raw_score, 2 + std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(s.score, (2 + std::sqrt(2.0)) / 4, 1e-6);
  EXPECT_EQ(s.path_cells, 2);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 0), Pair(1, 1)));
}

// N' = 2, M' = 1 (the 3x2 series): only the (2,1) step fits, A(2,1) = 2 s(q1,c1) + s(q2,c1) with
// c1 = (1,1): 3 / sqrt2, over 3.
TEST(AmssTest, HandComputedSlopeLimited2x1) {
  FeatureSequence b = ref::SequenceOf({{0, 0}, {1, 1}});
  MatchScore s = AmssScore(SeriesA(), b, Options(AmssForm::kSlopeLimited));
  EXPECT_NEAR(s.raw_score, 3 / std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(s.score, 1 / std::sqrt(2.0), 1e-6);
  EXPECT_EQ(s.path_cells, 2);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 0), Pair(1, 0)));
}

TEST(AmssTest, ObtuseAnglesScoreZero) {
  FeatureSequence a = ref::SequenceOf({{0, 0}, {1, 0}});
  FeatureSequence b = ref::SequenceOf({{0, 0}, {-1, 0.1f}});
  MatchScore s = AmssScore(a, b, Options(AmssForm::kUnconstrained));
  EXPECT_EQ(s.raw_score, 0);
  EXPECT_EQ(s.path_cells, 1);
}

TEST(AmssTest, BeyondTheSlopeLimitIsUnreachable) {
  std::mt19937 rng(1);
  FeatureSequence a = ref::RandomSequence(rng, 3, 3, 0, 0);  // 2 differences
  FeatureSequence b = ref::RandomSequence(rng, 6, 3, 0, 0);  // 5 differences > 2 x 2
  MatchScore s = AmssScore(a, b, Options(AmssForm::kSlopeLimited));
  EXPECT_EQ(s.score, 0);
  EXPECT_EQ(s.raw_score, 0);
  EXPECT_EQ(s.path_cells, 0);
  EXPECT_TRUE(s.path.empty());
  EXPECT_GT(AmssScore(a, b, Options(AmssForm::kUnconstrained)).path_cells, 0);
}

TEST(AmssTest, FewerThanTwoRowsScoreZero) {
  FeatureSequence one = ref::SequenceOf({{1, 2}});
  for (AmssForm form : {AmssForm::kSlopeLimited, AmssForm::kUnconstrained}) {
    MatchScore s = AmssScore(one, SeriesA(), Options(form));
    EXPECT_EQ(s.score, 0);
    EXPECT_EQ(s.path_cells, 0);
    EXPECT_TRUE(AmssScore(SeriesA(), FeatureSequence{}, Options(form)).path.empty());
  }
}

TEST(AmssTest, DefaultIsUnconstrained) {
  EXPECT_EQ(AmssOptions{}.form, AmssForm::kUnconstrained);
  EXPECT_EQ(static_cast<int>(AmssForm::kSlopeLimited), 0);
  EXPECT_EQ(static_cast<int>(AmssForm::kUnconstrained), 1);
}

TEST(AmssTest, MatchesReferenceOnRandomInputs) {
  std::mt19937 rng(777);
  std::uniform_int_distribution<int> len(1, 12), dims(1, 5);
  for (AmssForm form : {AmssForm::kUnconstrained, AmssForm::kSlopeLimited}) {
    int compared_paths = 0, reachable = 0;
    const int kCases = 600;
    for (int t = 0; t < kCases; ++t) {
      const int d = dims(rng);
      FeatureSequence a = ref::RandomSequence(rng, len(rng), d);
      FeatureSequence b = ref::RandomSequence(rng, len(rng), d);
      MatchScore s = AmssScore(a, b, Options(form));
      ref::RefScore r = form == AmssForm::kUnconstrained ? ref::AmssUnconstrained(a, b)
                                                         : ref::AmssSlopeLimited(a, b);
      ASSERT_TRUE(ref::Close(s.raw_score, r.raw)) << t << ": " << s.raw_score << " vs " << r.raw;
      if (r.cells > 0) ++reachable;
      if (form == AmssForm::kUnconstrained && r.cells > 0) {
        const std::vector<std::pair<int, int>> rows = ref::RowPath(s.path, a, b);
        ASSERT_TRUE(ref::IsStepPath(rows)) << t;
        ASSERT_EQ(static_cast<int>(rows.size()), s.path_cells) << t;
        ASSERT_TRUE(ref::Close(ref::PathValue(ref::LocalKind::kAmssSim, a, b, rows), r.raw)) << t;
        ASSERT_TRUE(ref::Close(s.score, s.raw_score / s.path_cells)) << t;
      } else {
        ASSERT_TRUE(ref::Close(s.score, r.score)) << t;
      }
      if (r.near_tie) continue;
      ++compared_paths;
      ASSERT_TRUE(ref::Close(s.score, r.score)) << t;
      ASSERT_EQ(s.path_cells, r.cells) << t;
      ASSERT_EQ(s.path, ref::FramePath(r, a, b)) << t;
    }
    EXPECT_GT(compared_paths, kCases / 3);
    EXPECT_GT(reachable, kCases / 3);
  }
}

TEST(AmssTest, PositiveScalingChangesNothing) {
  std::mt19937 rng(8);
  for (int t = 0; t < 50; ++t) {
    FeatureSequence a = ref::RandomSequence(rng, 12, 4);
    FeatureSequence b = ref::RandomSequence(rng, 9, 4);
    FeatureSequence scaled = b;
    scaled.features *= 0.01f;
    ComputeNorms(&scaled);
    for (AmssForm form : {AmssForm::kSlopeLimited, AmssForm::kUnconstrained}) {
      EXPECT_NEAR(AmssScore(a, b, Options(form)).score, AmssScore(a, scaled, Options(form)).score,
                  1e-5);
    }
  }
}

TEST(AmssTest, SelfIsTheBestMatch) {
  std::mt19937 rng(21);
  std::vector<FeatureSequence> seqs;
  for (int k = 0; k < 20; ++k) seqs.push_back(ref::RandomSequence(rng, 14 + k % 4, 6, 0, 0));
  for (AmssForm form : {AmssForm::kSlopeLimited, AmssForm::kUnconstrained}) {
    for (size_t q = 0; q < seqs.size(); ++q) {
      const double self = AmssScore(seqs[q], seqs[q], Options(form)).score;
      // Slope-limited: every path weighs N' + M' and the diagonal scores 1 per cell, the
      // maximum. Unconstrained: the raw sum prefers longer paths, so the mean is below 1.
      if (form == AmssForm::kSlopeLimited) {
        EXPECT_NEAR(self, 1.0, 1e-5);
      }
      for (size_t c = 0; c < seqs.size(); ++c) {
        if (c != q) {
          EXPECT_LT(AmssScore(seqs[q], seqs[c], Options(form)).score, self);
        }
      }
    }
  }
}

}  // namespace
}  // namespace mocapdb::engine
