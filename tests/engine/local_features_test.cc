// Tests for engine/local_features.h: equations (7), (8), (9) with t = 0, 1, 2 on a tiny
// hand-checked series, including clamping at both ends.
#include "engine/local_features.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

// v0 = (0, 10), v1 = (1, 20), v2 = (3, 40), v3 = (6, 80); differences (1, 10), (2, 20), (3, 40).
PoseMatrix Tiny() {
  PoseMatrix v(4, 2);
  v << 0, 10, 1, 20, 3, 40, 6, 80;
  return v;
}

FeatureMatrix Rows(int cols, const std::vector<std::vector<float>>& rows) {
  FeatureMatrix m(static_cast<Eigen::Index>(rows.size()), cols);
  for (size_t r = 0; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r].size(), static_cast<size_t>(cols));
    for (int c = 0; c < cols; ++c) m(static_cast<Eigen::Index>(r), c) = rows[r][c];
  }
  return m;
}

const std::vector<int> kKeys = {0, 2, 3};

TEST(LocalFeaturesTest, PositionsWidth0IsThePose) {
  EXPECT_EQ(LocalFeatures(Tiny(), kKeys, FeatureKind::kPositions, 0),
            Rows(2, {{0, 10}, {3, 40}, {6, 80}}));
}

TEST(LocalFeaturesTest, PositionsWidth1And2ClampAtBothEnds) {
  EXPECT_EQ(LocalFeatures(Tiny(), kKeys, FeatureKind::kPositions, 1),
            Rows(6, {{0, 10, 0, 10, 1, 20}, {1, 20, 3, 40, 6, 80}, {3, 40, 6, 80, 6, 80}}));
  EXPECT_EQ(LocalFeatures(Tiny(), {0, 3}, FeatureKind::kPositions, 2),
            Rows(10, {{0, 10, 0, 10, 0, 10, 1, 20, 3, 40}, {1, 20, 3, 40, 6, 80, 6, 80, 6, 80}}));
}

TEST(LocalFeaturesTest, DifferencesWidth0IsTheBackwardDifference) {
  EXPECT_EQ(LocalFeatures(Tiny(), kKeys, FeatureKind::kDifferences, 0),
            Rows(2, {{0, 0}, {2, 20}, {3, 40}}));
}

TEST(LocalFeaturesTest, DifferencesWidth1And2) {
  EXPECT_EQ(LocalFeatures(Tiny(), kKeys, FeatureKind::kDifferences, 1),
            Rows(4, {{0, 0, 1, 10}, {2, 20, 3, 40}, {3, 40, 0, 0}}));
  EXPECT_EQ(
      LocalFeatures(Tiny(), {0, 1, 3}, FeatureKind::kDifferences, 2),
      Rows(8,
           {{0, 0, 0, 0, 1, 10, 2, 20}, {0, 0, 1, 10, 2, 20, 3, 40}, {2, 20, 3, 40, 0, 0, 0, 0}}));
}

TEST(LocalFeaturesTest, BothConcatenatesPositionsAndDifferences) {
  for (int t : {0, 1, 2}) {
    const FeatureMatrix p = LocalFeatures(Tiny(), kKeys, FeatureKind::kPositions, t);
    const FeatureMatrix d = LocalFeatures(Tiny(), kKeys, FeatureKind::kDifferences, t);
    const FeatureMatrix b = LocalFeatures(Tiny(), kKeys, FeatureKind::kBoth, t);
    ASSERT_EQ(b.cols(), p.cols() + d.cols());
    EXPECT_EQ(b.leftCols(p.cols()), p) << t;
    EXPECT_EQ(b.rightCols(d.cols()), d) << t;
    EXPECT_EQ(b.cols(), LocalFeatureDims(FeatureKind::kBoth, t, 2));
  }
  EXPECT_EQ(LocalFeatureDims(FeatureKind::kPositions, 2, 66), 330);
  EXPECT_EQ(LocalFeatureDims(FeatureKind::kDifferences, 0, 66), 66);
  EXPECT_EQ(LocalFeatureDims(FeatureKind::kDifferences, 2, 66), 264);
}

TEST(LocalFeaturesTest, NoKeypointsGiveNoRows) {
  const FeatureMatrix m = LocalFeatures(Tiny(), {}, FeatureKind::kBoth, 1);
  EXPECT_EQ(m.rows(), 0);
  EXPECT_EQ(m.cols(), 10);
}

TEST(LocalFeaturesTest, ParseFeatureKind) {
  EXPECT_EQ(*ParseFeatureKind("7"), FeatureKind::kPositions);
  EXPECT_EQ(*ParseFeatureKind("positions"), FeatureKind::kPositions);
  EXPECT_EQ(*ParseFeatureKind("8"), FeatureKind::kDifferences);
  EXPECT_EQ(*ParseFeatureKind("Differences"), FeatureKind::kDifferences);
  EXPECT_EQ(*ParseFeatureKind("9"), FeatureKind::kBoth);
  EXPECT_EQ(*ParseFeatureKind("both"), FeatureKind::kBoth);
  EXPECT_EQ(*ParseFeatureKind(FeatureKindName(FeatureKind::kBoth)), FeatureKind::kBoth);
  EXPECT_THAT(ParseFeatureKind("10"),
              StatusIs(StatusCode::kInvalidArgument, "feature kind: unknown feature '10'"));
}

}  // namespace
}  // namespace mocapdb::engine
