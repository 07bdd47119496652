// Tests of engine/summary.h: exact PAA and statistics on a tiny hand-checked sequence, the
// fractional segment borders, length independence and the 1-frame case, option validation.
#include "engine/summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

FeatureSequence Sequence(std::initializer_list<std::initializer_list<float>> rows, double rate_hz) {
  FeatureMatrix m(static_cast<Eigen::Index>(rows.size()),
                  static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& r : rows) {
    Eigen::Index j = 0;
    for (float v : r) m(i, j++) = v;
    ++i;
  }
  return MakeSequence(std::move(m), rate_hz);
}

std::vector<float> ToVector(const Eigen::VectorXf& v) { return {v.data(), v.data() + v.size()}; }

TEST(SummaryTest, PiecewiseAggregateOfFourFramesIntoTwoSegments) {
  // Two dimensions; segment 0 = mean of frames 0, 1; segment 1 = mean of frames 2, 3.
  const FeatureSequence seq = Sequence({{1, 10}, {3, 20}, {5, 30}, {9, 60}}, 30);
  const SummaryOptions options{SummaryKind::kPiecewiseAggregate, 2};
  EXPECT_THAT(ToVector(SummaryVector(seq, options)), ::testing::ElementsAre(2, 15, 7, 45));
  EXPECT_EQ(SummaryLength(options, 2), 4);
}

TEST(SummaryTest, PiecewiseAggregateWeighsFramesStraddlingABorder) {
  // Three frames into two segments of 1.5 frames: (f0 + f1 / 2) / 1.5 and (f1 / 2 + f2) / 1.5.
  const FeatureSequence seq = Sequence({{0}, {3}, {6}}, 30);
  const SummaryOptions options{SummaryKind::kPiecewiseAggregate, 2};
  EXPECT_THAT(ToVector(SummaryVector(seq, options)), ::testing::ElementsAre(1, 5));
}

TEST(SummaryTest, PiecewiseAggregateOfOneFrameRepeatsIt) {
  const FeatureSequence seq = Sequence({{1.5f, -2}}, 30);
  const SummaryOptions options{SummaryKind::kPiecewiseAggregate, 3};
  EXPECT_THAT(ToVector(SummaryVector(seq, options)),
              ::testing::ElementsAre(1.5f, -2, 1.5f, -2, 1.5f, -2));
}

TEST(SummaryTest, StatisticsOfATinySequence) {
  // One dimension, values 1, 3, 5, 9 at 10 Hz: mean 4.5, population variance
  // (12.25 + 2.25 + 0.25 + 20.25) / 4 = 8.75, min 1, max 9, |velocity| (2 + 2 + 4) / 3 per frame
  // = 8/3 x 10 per second.
  const FeatureSequence seq = Sequence({{1, 0}, {3, 0}, {5, 0}, {9, 0}}, 10);
  const SummaryOptions options{SummaryKind::kStatistics, 8};
  const Eigen::VectorXf s = SummaryVector(seq, options);
  ASSERT_EQ(s.size(), 10);
  EXPECT_EQ(SummaryLength(options, 2), 10);
  EXPECT_FLOAT_EQ(s(0), 4.5f);
  EXPECT_FLOAT_EQ(s(2), std::sqrt(8.75f));
  EXPECT_FLOAT_EQ(s(4), 1);
  EXPECT_FLOAT_EQ(s(6), 9);
  EXPECT_FLOAT_EQ(s(8), 80.0f / 3);
  // The constant second dimension: mean 0, deviation 0, min 0, max 0, velocity 0.
  for (int block = 0; block < 5; ++block) EXPECT_EQ(s(2 * block + 1), 0) << block;
}

TEST(SummaryTest, StatisticsVelocityIsPerFrameWithoutARate) {
  const FeatureSequence seq = Sequence({{1}, {3}, {5}, {9}}, 0);
  const Eigen::VectorXf s = SummaryVector(seq, {SummaryKind::kStatistics, 8});
  EXPECT_FLOAT_EQ(s(4), 8.0f / 3);
}

TEST(SummaryTest, StatisticsOfOneFrame) {
  const FeatureSequence seq = Sequence({{2, -1}}, 30);
  EXPECT_THAT(ToVector(SummaryVector(seq, {SummaryKind::kStatistics, 8})),
              ::testing::ElementsAre(2, -1, 0, 0, 2, -1, 2, -1, 0, 0));
}

TEST(SummaryTest, LengthDoesNotDependOnSequenceLength) {
  std::mt19937 rng(7);
  std::normal_distribution<float> normal;
  for (const SummaryOptions options : {SummaryOptions{SummaryKind::kPiecewiseAggregate, 8},
                                       SummaryOptions{SummaryKind::kPiecewiseAggregate, 1},
                                       SummaryOptions{SummaryKind::kStatistics, 8}}) {
    for (int frames : {1, 2, 7, 8, 9, 100, 1001}) {
      FeatureMatrix m(frames, 66);
      for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
      const Eigen::VectorXf s = SummaryVector(MakeSequence(m, 30), options);
      EXPECT_EQ(s.size(), SummaryLength(options, 66)) << frames;
      EXPECT_TRUE(s.allFinite()) << frames;
    }
  }
}

TEST(SummaryTest, PiecewiseAggregateMeanIsTheSequenceMean) {
  // Property: the segments have equal length, so their mean is the mean of all frames.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> uniform(-1, 1);
  for (int frames : {1, 5, 13, 64}) {
    for (int segments : {1, 3, 8, 20}) {
      FeatureMatrix m(frames, 4);
      for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = uniform(rng);
      const Eigen::VectorXf s =
          SummaryVector(MakeSequence(m, 30), {SummaryKind::kPiecewiseAggregate, segments});
      const Eigen::VectorXf mean_of_segments =
          s.reshaped(4, segments).rowwise().mean();  // column j = segment j
      const Eigen::VectorXf mean_of_frames = m.colwise().mean().transpose();
      for (int j = 0; j < 4; ++j) {
        EXPECT_NEAR(mean_of_segments(j), mean_of_frames(j), 1e-5f)
            << frames << " frames, " << segments << " segments, dimension " << j;
      }
    }
  }
}

TEST(SummaryTest, ValidateOptions) {
  EXPECT_THAT(ValidateSummaryOptions({}), IsOk());
  EXPECT_THAT(ValidateSummaryOptions({SummaryKind::kPiecewiseAggregate, 0}),
              StatusIs(StatusCode::kInvalidArgument,
                       "summary options: segments must be in 1..1024, got 0"));
  EXPECT_THAT(ValidateSummaryOptions({SummaryKind::kPiecewiseAggregate, 1025}),
              StatusIs(StatusCode::kInvalidArgument, "got 1025"));
  EXPECT_THAT(ValidateSummaryOptions({static_cast<SummaryKind>(7), 8}),
              StatusIs(StatusCode::kInvalidArgument, "summary options: unknown kind 7"));
  // Statistics ignore segments.
  EXPECT_THAT(ValidateSummaryOptions({SummaryKind::kStatistics, 0}), IsOk());
}

}  // namespace
}  // namespace mocapdb::engine
