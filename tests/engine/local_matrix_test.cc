// Tests of engine::ComputeLocalMatrix (engine/local_matrix.h): hand-computed cells for each
// measure, pooling into group means with the groups' first frames, and agreement with the
// scorers (the sum of the matrix along the scorer's own path is its raw score).
#include "engine/local_matrix.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/altk.h"
#include "engine/dtw.h"

namespace mocapdb::engine {
namespace {

FeatureSequence Sequence(std::vector<std::vector<float>> rows, std::vector<int> frames = {}) {
  FeatureMatrix m(rows.size(), rows.front().size());
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = 0; j < rows[i].size(); ++j) m(i, j) = rows[i][j];
  }
  FeatureSequence s = MakeSequence(std::move(m), 30);
  if (!frames.empty()) {
    s.frames = frames;
    s.source_frames = frames.back() + 1;
  }
  return s;
}

TEST(LocalMatrixTest, AltkCellsAreCosinesOfTheRows) {
  const FeatureSequence a = Sequence({{1, 0}, {0, 2}}, {3, 8});
  const FeatureSequence b = Sequence({{2, 0}, {1, 1}, {0, -1}}, {0, 4, 9});
  const LocalMatrix m = ComputeLocalMatrix(Measure::kAltk, a, b, 100);
  EXPECT_EQ(m.kind, LocalMatrix::Kind::kSimilarity);
  ASSERT_EQ(m.rows, 2);
  ASSERT_EQ(m.cols, 3);
  EXPECT_EQ(m.row_frames, (std::vector<int>{3, 8}));  // keypoint frames, not indices
  EXPECT_EQ(m.col_frames, (std::vector<int>{0, 4, 9}));
  const float r = static_cast<float>(std::sqrt(0.5));
  const std::vector<float> expected = {1, r, 0, 0, r, -1};
  for (size_t c = 0; c < expected.size(); ++c) EXPECT_NEAR(m.values[c], expected[c], 1e-6) << c;
  EXPECT_NEAR(m.min, -1, 1e-6);
  EXPECT_NEAR(m.max, 1, 1e-6);
}

TEST(LocalMatrixTest, DtwCellsAreDistances) {
  const FeatureSequence a = Sequence({{0, 0}, {3, 4}});
  const FeatureSequence b = Sequence({{0, 0}, {0, 4}});
  const LocalMatrix m = ComputeLocalMatrix(Measure::kDtw, a, b, 100);
  EXPECT_EQ(m.kind, LocalMatrix::Kind::kDistance);
  ASSERT_EQ(m.values.size(), 4u);
  EXPECT_NEAR(m.values[0], 0, 1e-5);
  EXPECT_NEAR(m.values[1], 4, 1e-5);
  EXPECT_NEAR(m.values[2], 5, 1e-5);
  EXPECT_NEAR(m.values[3], 3, 1e-5);
}

TEST(LocalMatrixTest, AmssCellsAreClampedCosinesOfSteps) {
  // Steps of a: (1, 0), (0, 1); steps of b: (1, 0), (-1, 0).
  const FeatureSequence a = Sequence({{0, 0}, {1, 0}, {1, 1}});
  const FeatureSequence b = Sequence({{0, 0}, {2, 0}, {1, 0}});
  const LocalMatrix m = ComputeLocalMatrix(Measure::kAmss, a, b, 100);
  ASSERT_EQ(m.rows, 2);
  ASSERT_EQ(m.cols, 2);
  EXPECT_EQ(m.row_frames, (std::vector<int>{0, 1}));
  const std::vector<float> expected = {1, 0, 0, 0};  // the opposite step clamps to 0
  for (size_t c = 0; c < expected.size(); ++c) EXPECT_NEAR(m.values[c], expected[c], 1e-6) << c;
  // One frame has no step: an empty matrix.
  EXPECT_EQ(ComputeLocalMatrix(Measure::kAmss, Sequence({{1, 0}}), b, 10).rows, 0);
}

TEST(LocalMatrixTest, PoolsIntoGroupMeans) {
  // 4 x 4 distances pooled to 2 x 2: each cell the mean of a 2 x 2 block.
  const FeatureSequence a = Sequence({{0}, {1}, {2}, {3}});
  const FeatureSequence b = Sequence({{0}, {1}, {2}, {3}});
  const LocalMatrix m = ComputeLocalMatrix(Measure::kDtw, a, b, 2);
  ASSERT_EQ(m.rows, 2);
  ASSERT_EQ(m.cols, 2);
  EXPECT_EQ(m.row_frames, (std::vector<int>{0, 2}));
  EXPECT_EQ(m.col_frames, (std::vector<int>{0, 2}));
  // Block (0,0): |0-0|,|0-1|,|1-0|,|1-1| -> 0.5; block (0,1): 2,3,1,2 -> 2.
  EXPECT_NEAR(m.values[0], 0.5, 1e-5);
  EXPECT_NEAR(m.values[1], 2.0, 1e-5);
  EXPECT_NEAR(m.values[2], 2.0, 1e-5);
  EXPECT_NEAR(m.values[3], 0.5, 1e-5);
  // Uneven split: 5 rows into 2 groups of 3 and 2 (groups are contiguous, in order).
  const LocalMatrix u =
      ComputeLocalMatrix(Measure::kDtw, Sequence({{0}, {1}, {2}, {3}, {4}}), b, 2);
  EXPECT_EQ(u.row_frames, (std::vector<int>{0, 3}));
}

TEST(LocalMatrixTest, ScorersAddTheCellsOnTheirPaths) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0, 1);
  FeatureMatrix fa(23, 4), fb(31, 4);
  for (Eigen::Index i = 0; i < fa.size(); ++i) fa.data()[i] = noise(rng);
  for (Eigen::Index i = 0; i < fb.size(); ++i) fb.data()[i] = noise(rng);
  const FeatureSequence a = MakeSequence(fa, 30), b = MakeSequence(fb, 30);
  DtwOptions dtw;
  dtw.want_path = true;
  const MatchScore d = DtwScore(a, b, dtw);
  const LocalMatrix md = ComputeLocalMatrix(Measure::kDtw, a, b, 1000);
  double sum = 0;
  for (const auto& [i, j] : d.path) sum += md.values[static_cast<size_t>(i) * md.cols + j];
  EXPECT_NEAR(sum, d.raw_score, 1e-3 * std::abs(d.raw_score));
  AltkOptions altk;
  altk.want_path = true;
  const MatchScore s = AltkScore(a, b, altk);
  const LocalMatrix ms = ComputeLocalMatrix(Measure::kAltk, a, b, 1000);
  sum = 0;
  for (const auto& [i, j] : s.path) sum += ms.values[static_cast<size_t>(i) * ms.cols + j];
  EXPECT_NEAR(sum, s.raw_score, 1e-3 * std::max(1.0, std::abs(s.raw_score)));
}

}  // namespace
}  // namespace mocapdb::engine
