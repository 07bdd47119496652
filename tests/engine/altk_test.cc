// Tests for engine/altk.h: hand-computed values, agreement with the recursive reference on
// random inputs (scores and paths), invariances and edge cases.
#include "engine/altk.h"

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

AltkOptions WithPath() {
  AltkOptions o;
  o.want_path = true;
  return o;
}

// cos: c00 = 1, c01 = 1/sqrt2, c10 = 0, c11 = 1/sqrt2.
// SIM(1,1) = 0.7071, SIM(1,0) = 0 + 0.7071, SIM(0,1) = 0.7071 + 0.7071,
// SIM(0,0) = 1 + max(SIM(0,1), SIM(1,1), SIM(1,0)) = 1 + sqrt2; path (0,0) (0,1) (1,1).
TEST(AltkTest, HandComputed2x2) {
  FeatureSequence a = ref::SequenceOf({{1, 0}, {0, 1}});
  FeatureSequence b = ref::SequenceOf({{1, 0}, {1, 1}});
  a.frames = {10, 20};
  b.frames = {3, 7};
  MatchScore s = AltkScore(a, b, WithPath());
  EXPECT_NEAR(s.raw_score, 1 + std::sqrt(2.0), 1e-6);
  EXPECT_EQ(s.path_cells, 3);
  EXPECT_NEAR(s.score, (1 + std::sqrt(2.0)) / 3, 1e-6);
  EXPECT_THAT(s.path, ElementsAre(Pair(10, 3), Pair(10, 7), Pair(20, 7)));
  EXPECT_EQ(s.start_frame, -1);
}

// cos rows: a0 = (1,-1), a1 = a2 = (-1,1) against b. SIM(2,1) = 1, SIM(2,0) = 0, SIM(1,1) = 2,
// SIM(1,0) = 1, SIM(0,1) = 1, SIM(0,0) = 1 + 2 = 3 via the diagonal; path (0,0) (1,1) (2,1).
TEST(AltkTest, HandComputed3x2) {
  FeatureSequence a = ref::SequenceOf({{1, 0}, {-1, 0}, {-1, 0}});
  FeatureSequence b = ref::SequenceOf({{1, 0}, {-1, 0}});
  MatchScore s = AltkScore(a, b, WithPath());
  EXPECT_NEAR(s.raw_score, 3.0, 1e-6);
  EXPECT_EQ(s.path_cells, 3);
  EXPECT_NEAR(s.score, 1.0, 1e-6);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 0), Pair(1, 1), Pair(2, 1)));
}

// SIM(1,0) = -1 < 0 = an empty rest: the path stops after its first cell.
TEST(AltkTest, PathStopsWhenEveryContinuationIsNegative) {
  FeatureSequence a = ref::SequenceOf({{1, 0}, {-1, 0}});
  FeatureSequence b = ref::SequenceOf({{1, 0}});
  MatchScore s = AltkScore(a, b, WithPath());
  EXPECT_NEAR(s.raw_score, 1.0, 1e-6);
  EXPECT_EQ(s.path_cells, 1);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 0)));
}

TEST(AltkTest, EmptyScoresZero) {
  FeatureSequence a = ref::SequenceOf({{1, 0}});
  FeatureSequence empty;
  for (const MatchScore& s : {AltkScore(a, empty, WithPath()), AltkScore(empty, a, WithPath()),
                              AltkScore(empty, empty, WithPath())}) {
    EXPECT_EQ(s.score, 0);
    EXPECT_EQ(s.raw_score, 0);
    EXPECT_EQ(s.path_cells, 0);
    EXPECT_TRUE(s.path.empty());
  }
}

TEST(AltkTest, ZeroRowHasCosineZero) {
  FeatureSequence a = ref::SequenceOf({{0, 0, 0}});
  FeatureSequence b = ref::SequenceOf({{1, 2, 3}});
  MatchScore s = AltkScore(a, b, AltkOptions{});
  EXPECT_EQ(s.raw_score, 0);
  EXPECT_EQ(s.path_cells, 1);
}

TEST(AltkTest, MatchesReferenceOnRandomInputs) {
  std::mt19937 rng(20240601);
  std::uniform_int_distribution<int> len(1, 12), dims(1, 5);
  int compared_paths = 0;
  const int kCases = 600;
  for (int t = 0; t < kCases; ++t) {
    const int d = dims(rng);
    FeatureSequence a = ref::RandomSequence(rng, len(rng), d);
    FeatureSequence b = ref::RandomSequence(rng, len(rng), d);
    MatchScore s = AltkScore(a, b, WithPath());
    ref::RefScore r = ref::Altk(a, b);
    ASSERT_TRUE(ref::Close(s.raw_score, r.raw)) << t << ": " << s.raw_score << " vs " << r.raw;
    const std::vector<std::pair<int, int>> rows = ref::RowPath(s.path, a, b);
    ASSERT_TRUE(ref::IsStepPath(rows)) << t;
    ASSERT_EQ(static_cast<int>(rows.size()), s.path_cells) << t;
    ASSERT_EQ(rows.front(), std::make_pair(0, 0)) << t;
    ASSERT_TRUE(ref::Close(ref::PathValue(ref::LocalKind::kCosine, a, b, rows), r.raw)) << t;
    ASSERT_TRUE(ref::Close(s.score, s.raw_score / s.path_cells)) << t;
    if (r.near_tie) continue;
    ++compared_paths;
    ASSERT_TRUE(ref::Close(s.score, r.score)) << t;
    ASSERT_EQ(s.path_cells, r.cells) << t;
    ASSERT_EQ(s.path, ref::FramePath(r, a, b)) << t;
  }
  EXPECT_GT(compared_paths, kCases / 3);  // zero rows make many exact ties
}

TEST(AltkTest, PositiveScalingChangesNothing) {
  std::mt19937 rng(7);
  for (int t = 0; t < 50; ++t) {
    FeatureSequence a = ref::RandomSequence(rng, 10, 4);
    FeatureSequence b = ref::RandomSequence(rng, 8, 4);
    FeatureSequence scaled = a;
    scaled.features *= 37.5f;
    ComputeNorms(&scaled);
    MatchScore s1 = AltkScore(a, b, WithPath());
    MatchScore s2 = AltkScore(scaled, b, WithPath());
    EXPECT_NEAR(s1.score, s2.score, 1e-5);
    EXPECT_NEAR(s1.raw_score, s2.raw_score, 1e-4);
  }
}

TEST(AltkTest, SelfIsTheBestMatch) {
  std::mt19937 rng(11);
  std::vector<FeatureSequence> seqs;
  for (int k = 0; k < 20; ++k) seqs.push_back(ref::RandomSequence(rng, 15 + k % 5, 6, 0, 0));
  for (size_t q = 0; q < seqs.size(); ++q) {
    // Not 1: the raw sum prefers longer paths than the diagonal, which dilutes the mean.
    const double self = AltkScore(seqs[q], seqs[q], AltkOptions{}).score;
    for (size_t c = 0; c < seqs.size(); ++c) {
      if (c != q) {
        EXPECT_LT(AltkScore(seqs[q], seqs[c], AltkOptions{}).score, self);
      }
    }
  }
}

TEST(AltkTest, LongInputsSpanSeveralCostBlocks) {
  std::mt19937 rng(3);
  FeatureSequence a = ref::RandomSequence(rng, 75, 3);
  FeatureSequence b = ref::RandomSequence(rng, 40, 3);
  MatchScore s = AltkScore(a, b, WithPath());
  ref::RefScore r = ref::Altk(a, b);
  EXPECT_TRUE(ref::Close(s.raw_score, r.raw)) << s.raw_score << " vs " << r.raw;
  if (!r.near_tie) {
    EXPECT_EQ(s.path, ref::FramePath(r, a, b));
  }
}

}  // namespace
}  // namespace mocapdb::engine
