// Tests for engine/scorer.h: measure names and dispatch.
#include "engine/scorer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/engine/reference_scorers.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;
namespace ref = reference;

TEST(ScorerTest, ParsesEveryMeasureName) {
  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Measure parsed, ParseMeasure(MeasureName(m)));
    EXPECT_EQ(parsed, m);
  }
}

TEST(ScorerTest, UnknownNameListsTheChoices) {
  EXPECT_THAT(ParseMeasure("DTW"),
              StatusIs(StatusCode::kInvalidArgument,
                       "measure: unknown measure \"DTW\"; choose altk, dtw or amss"));
  EXPECT_THAT(ParseMeasure(""), StatusIs(StatusCode::kInvalidArgument, "unknown measure \"\""));
}

TEST(ScorerTest, DispatchesWithEachMeasuresOptions) {
  std::mt19937 rng(2);
  FeatureSequence a = ref::RandomSequence(rng, 20, 4);
  FeatureSequence b = ref::RandomSequence(rng, 30, 4);
  ScoreOptions options;
  options.dtw.band = 12;
  options.amss.form = AmssForm::kSlopeLimited;
  EXPECT_EQ(ScoreSequences(Measure::kAltk, a, b, options).raw_score,
            AltkScore(a, b, options.altk).raw_score);
  EXPECT_EQ(ScoreSequences(Measure::kDtw, a, b, options).raw_score,
            DtwScore(a, b, options.dtw).raw_score);
  EXPECT_EQ(ScoreSequences(Measure::kAmss, a, b, options).raw_score,
            AmssScore(a, b, options.amss).raw_score);
}

TEST(ScorerTest, WantPathOverridesEachMeasure) {
  std::mt19937 rng(3);
  FeatureSequence a = ref::RandomSequence(rng, 6, 2, 0, 0);
  FeatureSequence b = ref::RandomSequence(rng, 7, 2, 0, 0);
  ScoreOptions options;
  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    options.want_path = false;
    MatchScore without = ScoreSequences(m, a, b, options);
    EXPECT_TRUE(without.path.empty());
    EXPECT_GT(without.path_cells, 0);
    options.want_path = true;
    MatchScore with = ScoreSequences(m, a, b, options);
    EXPECT_EQ(static_cast<int>(with.path.size()), with.path_cells);
    EXPECT_EQ(with.score, without.score);
  }
}

}  // namespace
}  // namespace mocapdb::engine
