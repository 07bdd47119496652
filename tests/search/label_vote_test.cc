// Tests for search/label_vote.h: the weighted vote on hand-checked scores (weights exp(-(s_1 -
// s_i) / (s_1 - s_n)), confidence = the winner's share), its invariance under shifts and
// scalings of the scores, the Wilson interval, calibration and the held-out threshold choice on
// small hand-made points, and SuggestLabels on the demo archive (targets, neighbours, values).
#include "search/label_vote.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "cli/demo_motions.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::search {
namespace {

using testing::IsOk;
using testing::StatusIs;

VoteNeighbour N(int64_t id, std::string value, double score) {
  return {id, "m" + std::to_string(id), std::move(value), score, 0};
}

TEST(VoteOfTest, HandCheckedWeightsAndConfidence) {
  // Scores 0.9, 0.8 (walk) and 0.5 (run): spread 0.4, weights 1, e^-0.25, e^-1.
  const Vote vote = VoteOf({N(3, "run", 0.5), N(1, "walk", 0.9), N(2, "walk", 0.8)});
  EXPECT_EQ(vote.value, "walk");
  ASSERT_EQ(vote.neighbours.size(), 3u);
  EXPECT_EQ(vote.neighbours[0].motion_id, 1);
  EXPECT_EQ(vote.neighbours[1].motion_id, 2);
  EXPECT_EQ(vote.neighbours[2].motion_id, 3);
  EXPECT_DOUBLE_EQ(vote.neighbours[0].weight, 1.0);
  EXPECT_DOUBLE_EQ(vote.neighbours[1].weight, std::exp(-0.25));  // 0.7788
  EXPECT_DOUBLE_EQ(vote.neighbours[2].weight, std::exp(-1.0));   // 0.3679
  // (1 + 0.7788) / (1 + 0.7788 + 0.3679) = 0.828629
  EXPECT_NEAR(vote.confidence, 0.828629, 1e-6);
  EXPECT_DOUBLE_EQ(vote.confidence, (1 + std::exp(-0.25)) / (1 + std::exp(-0.25) + std::exp(-1.0)));
}

TEST(VoteOfTest, OneRunnerUpCanOutweighTwoWeakNeighbours) {
  // run 1.0 weighs 1; walk 0.0 and 0.0 weigh e^-1 each: 0.736 < 1, so run wins.
  const Vote vote = VoteOf({N(1, "walk", 0.0), N(2, "walk", 0.0), N(3, "run", 1.0)});
  EXPECT_EQ(vote.value, "run");
  EXPECT_DOUBLE_EQ(vote.confidence, 1 / (1 + 2 * std::exp(-1.0)));
}

TEST(VoteOfTest, WeightsDoNotDependOnTheScoresScaleOrShift) {
  // DTW-like negative distances, and the same list scaled by 3 and shifted by 7.
  const Vote a = VoteOf({N(1, "a", -1.0), N(2, "b", -2.0), N(3, "a", -5.0)});
  const Vote b = VoteOf({N(1, "a", 4.0), N(2, "b", 1.0), N(3, "a", -8.0)});
  ASSERT_EQ(a.neighbours.size(), b.neighbours.size());
  for (size_t i = 0; i < a.neighbours.size(); ++i) {
    EXPECT_DOUBLE_EQ(a.neighbours[i].weight, b.neighbours[i].weight) << i;
  }
  EXPECT_EQ(a.value, b.value);
  EXPECT_DOUBLE_EQ(a.confidence, b.confidence);
  EXPECT_DOUBLE_EQ(a.neighbours[1].weight, std::exp(-0.25));
}

TEST(VoteOfTest, EdgeCases) {
  const Vote none = VoteOf({});
  EXPECT_EQ(none.value, "");
  EXPECT_EQ(none.confidence, 0);
  // Equal scores weigh alike; a tie in weight goes to the best-ranked (here lowest id) value.
  const Vote tie = VoteOf({N(2, "b", 0.5), N(1, "a", 0.5)});
  EXPECT_EQ(tie.value, "a");
  EXPECT_DOUBLE_EQ(tie.confidence, 0.5);
  const Vote one = VoteOf({N(4, "x", -3.0)});
  EXPECT_EQ(one.value, "x");
  EXPECT_EQ(one.confidence, 1.0);
  // A non-finite score (DTW of a degenerate pair) weighs 0.
  const Vote inf = VoteOf({N(1, "a", 0.9), N(2, "b", -INFINITY), N(3, "a", 0.1)});
  EXPECT_EQ(inf.value, "a");
  EXPECT_EQ(inf.confidence, 1.0);
  EXPECT_EQ(inf.neighbours.back().motion_id, 2);
  EXPECT_EQ(inf.neighbours.back().weight, 0.0);
}

TEST(WilsonIntervalTest, KnownValues) {
  // 8 of 10, z = 1.96: centre (0.8 + z^2/20) / (1 + z^2/10) = 0.7167, half 0.2266.
  const Proportion p = WilsonInterval(8, 10);
  EXPECT_DOUBLE_EQ(p.value, 0.8);
  EXPECT_NEAR(p.lower, 0.4902, 1e-4);
  EXPECT_NEAR(p.upper, 0.9433, 1e-4);
  const Proportion all = WilsonInterval(126, 126);
  EXPECT_EQ(all.value, 1.0);
  EXPECT_NEAR(all.lower, 0.9704, 1e-4);
  EXPECT_NEAR(all.upper, 1.0, 1e-12);
  const Proportion empty = WilsonInterval(0, 0);
  EXPECT_EQ(empty.value, 0);
  EXPECT_EQ(empty.lower, 0);
  EXPECT_EQ(empty.upper, 1);
}

TEST(CalibrationTest, PrecisionAndCoveragePerThreshold) {
  const std::vector<CalibrationPoint> points = {
      {0.95, true, "x"}, {0.9, true, "x"}, {0.6, false, "y"}, {0.5, true, "y"}, {0.2, false, "z"}};
  const std::vector<CalibrationRow> rows = Calibrate(points, {0.0, 0.5, 0.7, 1.0});
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].applied, 5);
  EXPECT_EQ(rows[0].correct, 3);
  EXPECT_DOUBLE_EQ(rows[0].precision.value, 0.6);
  EXPECT_DOUBLE_EQ(rows[0].coverage.value, 1.0);
  EXPECT_EQ(rows[1].applied, 4);  // >= 0.5 includes 0.5
  EXPECT_EQ(rows[1].correct, 3);
  EXPECT_EQ(rows[2].applied, 2);
  EXPECT_DOUBLE_EQ(rows[2].precision.value, 1.0);
  EXPECT_DOUBLE_EQ(rows[2].coverage.value, 0.4);
  EXPECT_EQ(rows[3].applied, 0);
  EXPECT_EQ(rows[3].precision.value, 0);
}

TEST(CalibrationTest, ChooseThresholdByPointOrLowerBound) {
  // 20 right at 0.9, 1 wrong at 0.6, 3 right at 0.6, 2 wrong at 0.3.
  std::vector<CalibrationPoint> points;
  for (int i = 0; i < 20; ++i) points.push_back({0.9, true, ""});
  points.push_back({0.6, false, ""});
  for (int i = 0; i < 3; ++i) points.push_back({0.6, true, ""});
  points.push_back({0.3, false, ""});
  points.push_back({0.3, false, ""});
  const std::vector<double> t = {0.0, 0.3, 0.6, 0.9};
  // At 0.6: 23 of 24 = 95.8 %, lower bound 79.8 %; at 0.9: 20 of 20, lower bound 83.9 %.
  EXPECT_EQ(ChooseThreshold(points, t, 0.95, ThresholdRule::kPoint), 0.6);
  EXPECT_EQ(ChooseThreshold(points, t, 0.8, ThresholdRule::kLowerBound), 0.9);
  EXPECT_EQ(ChooseThreshold(points, t, 0.79, ThresholdRule::kLowerBound), 0.6);
  // Nothing reaches it: the highest threshold.
  EXPECT_EQ(ChooseThreshold(points, t, 0.99, ThresholdRule::kLowerBound), 0.9);
}

TEST(CalibrationTest, HeldOutFoldsUseThresholdsChosenWithoutThem) {
  // Fold a: right at 0.9, wrong at 0.5. Fold b: right at 0.5, right at 0.9. By point, 100 %:
  // trained on b (all right) fold a gets threshold 0 -> 1 of 2 right; trained on a fold b gets
  // 0.9 -> 1 of 1. Pooled: 2 of 3 applied right, 3 of 4 covered.
  const std::vector<CalibrationPoint> points = {
      {0.9, true, "a"}, {0.5, false, "a"}, {0.5, true, "b"}, {0.9, true, "b"}};
  const HeldOutCalibration held =
      CalibrateOnFolds(points, {0.0, 0.5, 0.9}, 1.0, ThresholdRule::kPoint);
  EXPECT_EQ(held.folds, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(held.chosen, (std::vector<double>{0.0, 0.9}));
  EXPECT_EQ(held.held_out.applied, 3);
  EXPECT_EQ(held.held_out.correct, 2);
  EXPECT_DOUBLE_EQ(held.held_out.coverage.value, 0.75);
  EXPECT_EQ(held.held_out.threshold, 0.9);  // the median of {0, 0.9} (upper)
}

class SuggestLabelsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_ / "demo.mocapdb";
    const std::vector<cli::DemoMotion> demo = cli::MakeDemoMotions(1, 2);
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, demo, false, &archive_));
  }
  mocapdb::testing::ScratchDir dir_;
  std::filesystem::path path_;
  testing::DemoArchive archive_;
};

TEST_F(SuggestLabelsTest, UnlabelledMotionsGetTheirNeighboursVote) {
  // Remove the given content of motions 1 and 6.
  {
    OpenOptions options;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, options));
    testing::ExecOrFail(archive.raw_handle(),
                        "DELETE FROM labels WHERE key = 'content' AND motion_id IN (1, 6)");
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchSession session, testing::OpenReadOnlySession(path_));
  SuggestOptions options;
  options.key = "content";
  options.k = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Suggestion> out, SuggestLabels(session, options));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].motion_id, 1);
  EXPECT_EQ(out[1].motion_id, 6);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo one, session.archive().Info(1));
  for (const Suggestion& s : out) {
    EXPECT_EQ(s.given, "");
    ASSERT_EQ(s.vote.neighbours.size(), 3u);
    for (const VoteNeighbour& n : s.vote.neighbours) {
      EXPECT_NE(n.motion_id, 1);  // unlabelled motions never vote
      EXPECT_NE(n.motion_id, 6);
    }
    // The neighbours are the query's own top 3 among labelled motions, best first.
    QueryOptions q;
    q.k = 3;
    q.where = "content IS NOT NULL";
    MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchResult r, session.QueryStored(s.motion_id, -1, -1, q));
    ASSERT_EQ(r.hits.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(s.vote.neighbours[i].motion_id, r.hits[i].motion_id);
      EXPECT_EQ(s.vote.neighbours[i].score, r.hits[i].score.score);
      EXPECT_EQ(s.vote.neighbours[i].value, r.hits[i].labels.at("content"));
    }
    EXPECT_GT(s.vote.confidence, 0);
    EXPECT_LE(s.vote.confidence, 1);
  }
  // The demo contents are far apart: the vote finds the removed value.
  const std::vector<cli::DemoMotion> demo = cli::MakeDemoMotions(1, 2);
  EXPECT_EQ(out[0].vote.value, demo[0].content);
  EXPECT_EQ(out[1].vote.value, demo[5].content);
}

TEST_F(SuggestLabelsTest, WhereTargetsLabelledMotionsAsLeaveOneOut) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchSession session, testing::OpenReadOnlySession(path_));
  SuggestOptions options;
  options.key = "content";
  options.where = "id <= 2";
  options.k = 2;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Suggestion> out, SuggestLabels(session, options));
  ASSERT_EQ(out.size(), 2u);
  for (const Suggestion& s : out) {
    EXPECT_NE(s.given, "");
    for (const VoteNeighbour& n : s.vote.neighbours) EXPECT_NE(n.motion_id, s.motion_id);
  }
  // Nothing lacks the label: no targets.
  options.where.clear();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(out, SuggestLabels(session, options));
  EXPECT_TRUE(out.empty());
  options.key = "";
  EXPECT_THAT(SuggestLabels(session, options).status(),
              StatusIs(StatusCode::kInvalidArgument, "suggest: empty --label"));
  options.key = "tempo";
  EXPECT_THAT(SuggestLabels(session, options).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "suggest: no motion has a given label \"tempo\" to vote with"));
  options.key = "content";
  options.k = 0;
  EXPECT_THAT(SuggestLabels(session, options).status(),
              StatusIs(StatusCode::kInvalidArgument, "-k must be >= 1"));
  options.k = 3;
  options.where = "nonsense_column = 1";
  EXPECT_THAT(SuggestLabels(session, options).status(),
              StatusIs(StatusCode::kInvalidArgument, "no such column: nonsense_column"));
}

}  // namespace
}  // namespace mocapdb::search
