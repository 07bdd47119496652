// Tests for engine/keypoints.h: both rules and both forms of rule 2 on tiny hand-checked series,
// the edge cases (0, 1, 2 frames; nothing selected), and the fraction mode's exact count.
#include "engine/keypoints.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::IsEmpty;

PoseMatrix Series(const std::vector<float>& values) {
  PoseMatrix p(static_cast<Eigen::Index>(values.size()), 1);
  for (size_t i = 0; i < values.size(); ++i) p(static_cast<Eigen::Index>(i), 0) = values[i];
  return p;
}

KeypointOptions Thresholds(double delta, double epsilon, bool literal = false) {
  KeypointOptions o;
  o.delta = delta;
  o.epsilon = epsilon;
  o.keep_fraction = 0;
  o.literal_rule2 = literal;
  return o;
}

TEST(KeypointsTest, Rule1KeepsLargeDeviationFromTheNeighbourMean) {
  // Second differences at frames 1..3: 3, -6, 3; so ||u_i - v_i|| = 1, 2, 1.
  const PoseMatrix v = Series({0, 0, 3, 0, 0});
  EXPECT_THAT(SelectKeypoints(v, Thresholds(1.5, 0.1)), ElementsAre(0, 2, 4));
  EXPECT_THAT(SelectKeypoints(v, Thresholds(0.5, 0.1)), ElementsAre(0, 1, 2, 3, 4));
  EXPECT_THAT(SelectKeypoints(v, Thresholds(2.5, 0.1)), ElementsAre(0, 4));
}

TEST(KeypointsTest, Rule1UsesTheNormOfThePose) {
  PoseMatrix v(3, 2);
  v << 0, 0, 1.5f, 2, 0, 0;  // second difference (-3, -4): deviation 5/3
  EXPECT_THAT(SelectKeypoints(v, Thresholds(1.6, 0)), ElementsAre(0, 1, 2));
  EXPECT_THAT(SelectKeypoints(v, Thresholds(1.7, 0)), ElementsAre(0, 2));
}

TEST(KeypointsTest, Rule2SentenceKeepsSmallSecondDifference) {
  // Δ²v_i = v_{i+1} - 2 v_i + v_{i-1} at frames 1..4: 0, 0, 1, 0.
  const PoseMatrix v = Series({0, 1, 2, 3, 5, 7});
  EXPECT_THAT(SelectKeypoints(v, Thresholds(100, 0.5)), ElementsAre(0, 1, 2, 4, 5));
  EXPECT_THAT(SelectKeypoints(v, Thresholds(100, 1.5)), ElementsAre(0, 1, 2, 3, 4, 5));
}

TEST(KeypointsTest, Rule2LiteralKeepsSmallForwardDifference) {
  // The printed Δ²v_i = v_{i+1} - v_i at frames 1..4: 1, 1, 2, 2.
  const PoseMatrix v = Series({0, 1, 2, 3, 5, 7});
  EXPECT_THAT(SelectKeypoints(v, Thresholds(100, 1.5, true)), ElementsAre(0, 1, 2, 5));
  EXPECT_THAT(SelectKeypoints(v, Thresholds(100, 0.5, true)), ElementsAre(0, 5));
}

TEST(KeypointsTest, UnionOfBothRules) {
  // Deviations 1/3, 2/3, 1 ... : series 0, 0, 1, 0, 0, 0 has second differences 1, -2, 1, 0.
  const PoseMatrix v = Series({0, 0, 1, 0, 0, 0});
  // Rule 1 (> 0.5): frame 2 (2/3). Rule 2 (< 0.5): frame 4 (0).
  EXPECT_THAT(SelectKeypoints(v, Thresholds(0.5, 0.5)), ElementsAre(0, 2, 4, 5));
}

TEST(KeypointsTest, NothingSelectedKeepsFirstAndLast) {
  const PoseMatrix line = Series({0, 1, 2, 3, 4});  // zero curvature, unit speed
  EXPECT_THAT(SelectKeypoints(line, Thresholds(1.0, 0.0)), ElementsAre(0, 4));
  EXPECT_THAT(SelectKeypoints(line, Thresholds(1.0, 1.0, true)), ElementsAre(0, 4));
}

TEST(KeypointsTest, TinyMotions) {
  for (const KeypointOptions& o : {Thresholds(1, 0.1), KeypointOptions{}}) {
    EXPECT_THAT(SelectKeypoints(PoseMatrix(0, 3), o), IsEmpty());
    EXPECT_THAT(SelectKeypoints(Series({5}), o), ElementsAre(0));
    EXPECT_THAT(SelectKeypoints(Series({5, 6}), o), ElementsAre(0, 1));
  }
}

TEST(KeypointsTest, FractionRanksByDeviation) {
  KeypointOptions o;
  o.keep_fraction = 3.0 / 7.0;  // 3 of 7 frames
  EXPECT_THAT(SelectKeypoints(Series({0, 0, 3, 0, 0, 1, 1}), o), ElementsAre(0, 2, 6));
  o.keep_fraction = 4.0 / 7.0;  // next largest deviations: frames 1, 3 (1 each), 4 and 5 (1/3)
  EXPECT_THAT(SelectKeypoints(Series({0, 0, 3, 0, 0, 1, 1}), o), ElementsAre(0, 1, 2, 6));
  o.keep_fraction = 1;
  EXPECT_THAT(SelectKeypoints(Series({0, 0, 3, 0}), o), ElementsAre(0, 1, 2, 3));
}

TEST(KeypointsTest, EvenSpacingIgnoresTheDeviation) {
  KeypointOptions o;
  o.spacing = KeypointSpacing::kEven;
  o.keep_fraction = 3.0 / 7.0;  // 3 of 7 frames: 0, 3, 6, whatever the series
  EXPECT_THAT(SelectKeypoints(Series({0, 0, 3, 0, 0, 1, 1}), o), ElementsAre(0, 3, 6));
  // 4 of 10 frames: k * 9 / 3 = 0, 3, 6, 9.
  o.keep_fraction = 0.4;
  EXPECT_THAT(SelectKeypoints(Series({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}), o), ElementsAre(0, 3, 6, 9));
  // 3 of 10: k * 9 / 2 = 0, 4.5 -> 5 (half up), 9. 4 of 8: k * 7 / 3 = 0, 2.33, 4.67, 7.
  o.keep_fraction = 0.3;
  EXPECT_THAT(SelectKeypoints(Series({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}), o), ElementsAre(0, 5, 9));
  o.keep_fraction = 0.5;
  EXPECT_THAT(SelectKeypoints(Series({0, 1, 2, 3, 4, 5, 6, 7}), o), ElementsAre(0, 2, 5, 7));
  // Threshold mode does not look at the spacing.
  KeypointOptions t = Thresholds(1, 0.1);
  t.spacing = KeypointSpacing::kEven;
  EXPECT_EQ(SelectKeypoints(Series({0, 0, 3, 0, 0, 1, 1}), t),
            SelectKeypoints(Series({0, 0, 3, 0, 0, 1, 1}), Thresholds(1, 0.1)));
}

TEST(KeypointsTest, SlotsTakeEachSlotsPeak) {
  KeypointOptions o;
  o.spacing = KeypointSpacing::kSlots;
  // 4 of 8 frames: first, last, and the peaks of the interior's 2 slots, frames 1-3 and 4-6.
  o.keep_fraction = 0.5;
  const PoseMatrix v = Series({0, 0, 3, 0, 0, 1, 1, 1});
  // Deviations^2: f1 (0-0+3)^2 = 9, f2 (0-6+0)^2 = 36, f3 (3-0+0)^2 = 9, f4 (0-0+1)^2 = 1,
  // f5 (0-2+1)^2 = 1, f6 (1-2+1)^2 = 0: slot 1-3 gives 2, slot 4-6 gives 4 (ties: earliest).
  EXPECT_THAT(SelectKeypoints(v, o), ElementsAre(0, 2, 4, 7));
  // Rule 1 over the whole clip takes the two largest: frames 1 and 2 (or 3), not one per slot.
  o.spacing = KeypointSpacing::kDeviation;
  EXPECT_THAT(SelectKeypoints(v, o), ElementsAre(0, 1, 2, 7));
  // 2 frames: only the first and last.
  o.spacing = KeypointSpacing::kSlots;
  o.keep_fraction = 0.25;
  EXPECT_THAT(SelectKeypoints(v, o), ElementsAre(0, 7));
}

TEST(KeypointsTest, FractionGivesTheRequestedCountOnRandomSeries) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0, 1);
  for (int n : {3, 10, 57, 200, 1001}) {
    PoseMatrix v(n, 6);
    for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] = noise(rng);
    for (double fraction : {0.05, 0.1, 0.25, 0.5, 0.9}) {
      for (KeypointSpacing spacing :
           {KeypointSpacing::kDeviation, KeypointSpacing::kEven, KeypointSpacing::kSlots}) {
        KeypointOptions o;
        o.keep_fraction = fraction;
        o.spacing = spacing;
        const std::vector<int> kept = SelectKeypoints(v, o);
        EXPECT_LE(std::abs(static_cast<double>(kept.size()) - std::max(2.0, fraction * n)), 1.0)
            << "n " << n << " fraction " << fraction;
        ASSERT_GE(kept.size(), 2u);
        EXPECT_EQ(kept.front(), 0);
        EXPECT_EQ(kept.back(), n - 1);
        for (size_t i = 1; i < kept.size(); ++i) ASSERT_LT(kept[i - 1], kept[i]);
      }
    }
  }
}

// Issue 16: the one keep_fraction rule, its edges included.
TEST(KeypointsTest, ValidateKeepFraction) {
  EXPECT_THAT(ValidateKeepFraction(0), IsOk());
  EXPECT_THAT(ValidateKeepFraction(1), IsOk());
  EXPECT_THAT(ValidateKeepFraction(0.5), IsOk());
  EXPECT_THAT(ValidateKeepFraction(-0.1),
              StatusIs(StatusCode::kInvalidArgument,
                       "keypoints: keep_fraction must be in [0, 1], not -0.100000"));
  EXPECT_THAT(ValidateKeepFraction(1.5),
              StatusIs(StatusCode::kInvalidArgument,
                       "keypoints: keep_fraction must be in [0, 1], not 1.500000"));
  EXPECT_THAT(ValidateKeepFraction(NAN),
              StatusIs(StatusCode::kInvalidArgument, "keypoints: keep_fraction must be in [0, 1]"));
}

TEST(KeypointsTest, ValidateOptions) {
  EXPECT_THAT(ValidateKeypointOptions(KeypointOptions{}), IsOk());
  EXPECT_THAT(ValidateKeypointOptions(Thresholds(-1, 0.1)),
              StatusIs(StatusCode::kInvalidArgument, "keypoints: delta must be >= 0"));
  EXPECT_THAT(ValidateKeypointOptions(Thresholds(1, NAN)),
              StatusIs(StatusCode::kInvalidArgument, "keypoints: epsilon must be >= 0"));
  KeypointOptions o;
  o.keep_fraction = 1.5;
  EXPECT_THAT(ValidateKeypointOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "keep_fraction must be in [0, 1]"));
  o = KeypointOptions{};
  o.spacing = static_cast<KeypointSpacing>(3);
  EXPECT_THAT(ValidateKeypointOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "keypoints: unknown keypoint spacing 3"));
}

}  // namespace
}  // namespace mocapdb::engine
