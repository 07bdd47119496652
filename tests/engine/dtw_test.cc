// Tests for engine/dtw.h: hand-computed values, agreement with the recursive reference (with and
// without a band), identical inputs, band widening, edge cases.
#include "engine/dtw.h"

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

DtwOptions WithPath(int band = -1) {
  DtwOptions o;
  o.band = band;
  o.want_path = true;
  return o;
}

// d = [[0, 2], [1, 1]]; D(1,1) = 1 + min(0, 2, 1) = 1 via the diagonal.
TEST(DtwTest, HandComputed2x2) {
  FeatureSequence a = ref::SequenceOf({{0}, {1}});
  FeatureSequence b = ref::SequenceOf({{0}, {2}});
  MatchScore s = DtwScore(a, b, WithPath());
  EXPECT_FLOAT_EQ(s.raw_score, 1.0);
  EXPECT_EQ(s.path_cells, 2);
  EXPECT_FLOAT_EQ(s.score, -0.5);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 0), Pair(1, 1)));
}

// d = [[0, 2], [1, 1], [2, 0]]. D(2,1) = 0 + min(D(1,0) = 1, D(1,1) = 1, D(2,0) = 3): a tie
// between the diagonal and (i-1, j); the diagonal wins, so the path is (0,0) (1,0) (2,1).
TEST(DtwTest, HandComputed3x2WithTie) {
  FeatureSequence a = ref::SequenceOf({{0}, {1}, {2}});
  FeatureSequence b = ref::SequenceOf({{0}, {2}});
  b.frames = {5, 9};
  MatchScore s = DtwScore(a, b, WithPath());
  EXPECT_FLOAT_EQ(s.raw_score, 1.0);
  EXPECT_EQ(s.path_cells, 3);
  EXPECT_FLOAT_EQ(s.score, -1.0 / 3);
  EXPECT_THAT(s.path, ElementsAre(Pair(0, 5), Pair(1, 5), Pair(2, 9)));
}

TEST(DtwTest, EmptyHasNoAlignment) {
  FeatureSequence a = ref::SequenceOf({{1, 0}});
  MatchScore s = DtwScore(a, FeatureSequence{}, WithPath());
  EXPECT_TRUE(std::isinf(s.raw_score) && s.raw_score > 0);
  EXPECT_TRUE(std::isinf(s.score) && s.score < 0);
  EXPECT_EQ(s.path_cells, 0);
  EXPECT_TRUE(s.path.empty());
}

TEST(DtwTest, MatchesReferenceOnRandomInputs) {
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> len(1, 12), dims(1, 5), band(-1, 5);
  int compared_paths = 0;
  const int kCases = 600;
  for (int t = 0; t < kCases; ++t) {
    const int d = dims(rng);
    FeatureSequence a = ref::RandomSequence(rng, len(rng), d);
    FeatureSequence b = ref::RandomSequence(rng, len(rng), d);
    const int w = band(rng);
    MatchScore s = DtwScore(a, b, WithPath(w));
    ref::RefScore r = ref::Dtw(a, b, w);
    ASSERT_TRUE(ref::Close(s.raw_score, r.raw)) << t << ": " << s.raw_score << " vs " << r.raw;
    const std::vector<std::pair<int, int>> rows = ref::RowPath(s.path, a, b);
    ASSERT_TRUE(ref::IsStepPath(rows)) << t;
    ASSERT_EQ(static_cast<int>(rows.size()), s.path_cells) << t;
    ASSERT_EQ(rows.front(), std::make_pair(0, 0)) << t;
    ASSERT_EQ(rows.back(), std::make_pair(a.length() - 1, b.length() - 1)) << t;
    ASSERT_TRUE(ref::Close(ref::PathValue(ref::LocalKind::kDistance, a, b, rows), r.raw)) << t;
    ASSERT_TRUE(ref::Close(s.score, -(s.raw_score / s.path_cells))) << t;
    if (r.near_tie) continue;
    ++compared_paths;
    ASSERT_TRUE(ref::Close(s.score, r.score)) << t;
    ASSERT_EQ(s.path_cells, r.cells) << t;
    ASSERT_EQ(s.path, ref::FramePath(r, a, b)) << t;
  }
  EXPECT_GT(compared_paths, kCases / 3);  // zero rows make many exact ties
}

TEST(DtwTest, IdenticalIsExactlyZero) {
  std::mt19937 rng(5);
  FeatureSequence a = ref::RandomSequence(rng, 60, 66, 0, 0);
  a.features.array() += 150.0f;  // far from the origin, like positions in centimetres
  ComputeNorms(&a);
  MatchScore s = DtwScore(a, a, WithPath());
  EXPECT_EQ(s.raw_score, 0.0);
  EXPECT_EQ(s.score, 0.0);
  EXPECT_EQ(s.path_cells, 60);
  for (const auto& [i, j] : s.path) EXPECT_EQ(i, j);
}

TEST(DtwTest, NoBandEqualsAWideBand) {
  std::mt19937 rng(9);
  for (int t = 0; t < 50; ++t) {
    FeatureSequence a = ref::RandomSequence(rng, 5 + t % 9, 3);
    FeatureSequence b = ref::RandomSequence(rng, 4 + t % 7, 3);
    MatchScore free = DtwScore(a, b, WithPath(-1));
    MatchScore wide = DtwScore(a, b, WithPath(std::max(a.length(), b.length())));
    EXPECT_EQ(free.raw_score, wide.raw_score);
    EXPECT_EQ(free.path, wide.path);
  }
}

TEST(DtwTest, BandIsWidenedToTheLengthDifference) {
  EXPECT_EQ(EffectiveDtwBand(-1, 3, 9), -1);
  EXPECT_EQ(EffectiveDtwBand(0, 3, 9), 6);
  EXPECT_EQ(EffectiveDtwBand(10, 3, 9), 10);
  std::mt19937 rng(13);
  FeatureSequence a = ref::RandomSequence(rng, 4, 2);
  FeatureSequence b = ref::RandomSequence(rng, 9, 2);
  MatchScore narrow = DtwScore(a, b, WithPath(0));
  MatchScore five = DtwScore(a, b, WithPath(5));
  EXPECT_TRUE(std::isfinite(narrow.raw_score));
  EXPECT_EQ(narrow.raw_score, five.raw_score);
}

TEST(DtwTest, BandNeverImprovesTheScore) {
  std::mt19937 rng(17);
  for (int t = 0; t < 50; ++t) {
    FeatureSequence a = ref::RandomSequence(rng, 40, 4);
    FeatureSequence b = ref::RandomSequence(rng, 45, 4);
    EXPECT_GE(DtwScore(a, b, WithPath(5)).raw_score + 1e-9, DtwScore(a, b, WithPath()).raw_score);
  }
}

}  // namespace
}  // namespace mocapdb::engine
