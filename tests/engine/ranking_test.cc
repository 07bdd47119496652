// Tests for engine/ranking.h: the ranked-list measures on hand-checked rankings (the expected
// numbers worked out by hand in the comments), a perfect and a reversed ranking, the chance
// levels against their closed forms by hand and against every permutation of small rankings, the
// ranking order (ties, NaN), the bootstrap's properties (contains the mean, narrows with more
// queries, the same seed gives the same interval), and the fold protocol on a hand-made set
// where the honest choice differs from the best one.
#include "engine/ranking.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;

constexpr double kTol = 1e-12;

TEST(RankingTest, HandCheckedRanking) {
  // Relevance in rank order: 1 0 1 0 0 1 (N = 6, R = 3).
  // AP = (1/1 + 2/3 + 3/6) / 3 = 13/18. Hits in the first 1 / 5 / 10 (= 6): 1 / 2 / 3.
  // DCG = 1/log2(2) + 1/log2(4) + 1/log2(7); IDCG = 1/log2(2) + 1/log2(3) + 1/log2(4).
  const QueryRanking r = MeasureRanking({true, false, true, false, false, true});
  EXPECT_EQ(r.candidates, 6);
  EXPECT_EQ(r.relevant, 3);
  EXPECT_NEAR(r.values[kAveragePrecision], 13.0 / 18, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt1], 1.0, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt5], 2.0 / 5, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt10], 3.0 / 10, kTol);
  EXPECT_NEAR(r.values[kRecallAt1], 1.0 / 3, kTol);
  EXPECT_NEAR(r.values[kRecallAt5], 2.0 / 3, kTol);
  EXPECT_NEAR(r.values[kRecallAt10], 1.0, kTol);
  EXPECT_NEAR(r.values[kNdcgAt10], (1 + 0.5 + 1 / std::log2(7.0)) / (1 + 1 / std::log2(3.0) + 0.5),
              kTol);
  EXPECT_NEAR(r.values[kNdcgAt10], 0.871078, 1e-6);  // the same, as a number
}

TEST(RankingTest, OnlyTheFirstTenCountForNdcg) {
  // 12 candidates, the only relevant one at rank 11: AP = 1/11, every @k figure 0.
  std::vector<bool> relevance(12, false);
  relevance[10] = true;
  const QueryRanking r = MeasureRanking(relevance);
  EXPECT_NEAR(r.values[kAveragePrecision], 1.0 / 11, kTol);
  for (int m = kPrecisionAt1; m <= kNdcgAt10; ++m) EXPECT_EQ(r.values[m], 0.0) << m;
}

TEST(RankingTest, PerfectRankingGivesOneWhereverOneIsReachable) {
  // 12 relevant first, then 3 others: AP, P@k and NDCG@10 are 1; R@k = min(k, 12) / 12.
  std::vector<bool> relevance(12, true);
  relevance.insert(relevance.end(), 3, false);
  const QueryRanking r = MeasureRanking(relevance);
  for (int m : {kAveragePrecision, kPrecisionAt1, kPrecisionAt5, kPrecisionAt10, kNdcgAt10}) {
    EXPECT_NEAR(r.values[m], 1.0, kTol) << RankingMeasureKey(m);
  }
  EXPECT_NEAR(r.values[kRecallAt1], 1.0 / 12, kTol);
  EXPECT_NEAR(r.values[kRecallAt5], 5.0 / 12, kTol);
  EXPECT_NEAR(r.values[kRecallAt10], 10.0 / 12, kTol);
  // With R = 3 and a perfect ranking, R@5 = R@10 = 1 and P@5 = 3/5.
  const QueryRanking three = MeasureRanking({true, true, true, false, false, false});
  EXPECT_NEAR(three.values[kAveragePrecision], 1.0, kTol);
  EXPECT_NEAR(three.values[kNdcgAt10], 1.0, kTol);
  EXPECT_NEAR(three.values[kRecallAt5], 1.0, kTol);
  EXPECT_NEAR(three.values[kPrecisionAt5], 3.0 / 5, kTol);
}

TEST(RankingTest, ReversedRanking) {
  // 0 0 0 1 1 (N = 5, R = 2): AP = (1/4 + 2/5) / 2 = 13/40; P@1 0, P@5 2/5, P@10 2/10;
  // R@1 0, R@5 = R@10 = 1; NDCG = (1/log2(5) + 1/log2(6)) / (1 + 1/log2(3)).
  const QueryRanking r = MeasureRanking({false, false, false, true, true});
  EXPECT_NEAR(r.values[kAveragePrecision], 13.0 / 40, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt1], 0.0, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt5], 0.4, kTol);
  EXPECT_NEAR(r.values[kPrecisionAt10], 0.2, kTol);
  EXPECT_NEAR(r.values[kRecallAt1], 0.0, kTol);
  EXPECT_NEAR(r.values[kRecallAt5], 1.0, kTol);
  EXPECT_NEAR(r.values[kRecallAt10], 1.0, kTol);
  EXPECT_NEAR(r.values[kNdcgAt10],
              (1 / std::log2(5.0) + 1 / std::log2(6.0)) / (1 + 1 / std::log2(3.0)), kTol);
}

TEST(RankingTest, ChanceLevelsHandChecked) {
  // N = 3, R = 1: the relevant one is at rank 1, 2 or 3: E[AP] = (1 + 1/2 + 1/3) / 3 = 11/18;
  // E[P@1] = 1/3, E[P@5] = 1/5 (one hit in 3 ranks, over 5), E[R@1] = 1/3, E[R@5] = 1;
  // E[NDCG] = (1 + 1/log2(3) + 1/2) / 3.
  const QueryRanking c = ChanceRanking(3, 1);
  EXPECT_NEAR(c.values[kAveragePrecision], 11.0 / 18, kTol);
  EXPECT_NEAR(c.values[kPrecisionAt1], 1.0 / 3, kTol);
  EXPECT_NEAR(c.values[kPrecisionAt5], 1.0 / 5, kTol);
  EXPECT_NEAR(c.values[kPrecisionAt10], 1.0 / 10, kTol);
  EXPECT_NEAR(c.values[kRecallAt1], 1.0 / 3, kTol);
  EXPECT_NEAR(c.values[kRecallAt5], 1.0, kTol);
  EXPECT_NEAR(c.values[kNdcgAt10], (1 + 1 / std::log2(3.0) + 0.5) / 3, kTol);
  // Every candidate relevant: a random ranking is perfect. One candidate: also.
  EXPECT_NEAR(ChanceRanking(4, 4).values[kAveragePrecision], 1.0, kTol);
  EXPECT_NEAR(ChanceRanking(1, 1).values[kAveragePrecision], 1.0, kTol);
  // P@k = R / N for k <= N: 14 relevant of 173 (a Bandai gesture).
  EXPECT_NEAR(ChanceRanking(173, 14).values[kPrecisionAt10], 14.0 / 173, kTol);
}

TEST(RankingTest, ChanceLevelsAreTheMeanOverEveryPermutation) {
  for (const auto& [n, r] : std::vector<std::pair<int, int>>{{2, 1}, {5, 2}, {7, 3}, {8, 1}}) {
    std::vector<bool> relevance(n, false);
    for (int i = n - r; i < n; ++i) relevance[i] = true;  // sorted: the first permutation
    std::array<double, kRankingMeasures> sum{};
    int permutations = 0;
    do {
      const QueryRanking q = MeasureRanking(relevance);
      for (int m = 0; m < kRankingMeasures; ++m) sum[m] += q.values[m];
      ++permutations;
    } while (std::next_permutation(relevance.begin(), relevance.end()));
    const QueryRanking chance = ChanceRanking(n, r);
    for (int m = 0; m < kRankingMeasures; ++m) {
      EXPECT_NEAR(chance.values[m], sum[m] / permutations, 1e-12)
          << "N " << n << " R " << r << " " << RankingMeasureKey(m);
    }
  }
}

TEST(RankingTest, RankByScoreOrdersTiesByIndexAndNaNLast) {
  const double nan = std::nan("");
  const std::vector<double> scores = {0.5, 0.9, 0.5, nan, 0.9, -1e300};
  EXPECT_THAT(RankByScore(scores, {0, 1, 2, 3, 4, 5}), ElementsAre(1, 4, 0, 2, 5, 3));
  EXPECT_THAT(RankByScore(scores, {5, 3, 2}), ElementsAre(2, 5, 3));
}

TEST(BootstrapTest, IntervalContainsTheMeanAndNarrowsWithMoreQueries) {
  const std::vector<double> pattern = {0, 1, 1, 0, 1, 0.5, 0.25, 1};  // mean 0.59375
  double previous_width = 2;
  for (int copies : {2, 8, 32}) {
    std::vector<double> values;
    for (int c = 0; c < copies; ++c) values.insert(values.end(), pattern.begin(), pattern.end());
    const std::vector<Interval> i = BootstrapMeans({values}, BootstrapOptions{});
    ASSERT_EQ(i.size(), 1u);
    EXPECT_LT(i[0].lower, 0.59375) << copies;
    EXPECT_GT(i[0].upper, 0.59375) << copies;
    const double width = i[0].upper - i[0].lower;
    EXPECT_LT(width, previous_width) << copies;
    previous_width = width;
  }
  // About 2 x 1.96 x sd / sqrt(n) for 256 queries: sd 0.3897, so about 0.095.
  EXPECT_NEAR(previous_width, 0.095, 0.02);
}

TEST(BootstrapTest, SameSeedSameIntervalOtherSeedAnother) {
  const std::vector<double> values = {0, 1, 1, 0, 1, 0.5, 0.25, 1, 0, 0, 1};
  BootstrapOptions a;
  a.seed = 7;
  const std::vector<Interval> first = BootstrapMeans({values, values}, a);
  const std::vector<Interval> again = BootstrapMeans({values, values}, a);
  EXPECT_EQ(first[0].lower, again[0].lower);
  EXPECT_EQ(first[0].upper, again[0].upper);
  // Columns share the draws: equal columns, equal intervals.
  EXPECT_EQ(first[0].lower, first[1].lower);
  EXPECT_EQ(first[0].upper, first[1].upper);
  BootstrapOptions b = a;
  b.seed = 8;
  const std::vector<Interval> other = BootstrapMeans({values}, b);
  EXPECT_TRUE(other[0].lower != first[0].lower || other[0].upper != first[0].upper);
}

TEST(BootstrapTest, ConstantValuesAndOneResample) {
  const std::vector<Interval> i = BootstrapMeans({{0.25, 0.25, 0.25}}, BootstrapOptions{});
  EXPECT_DOUBLE_EQ(i[0].lower, 0.25);
  EXPECT_DOUBLE_EQ(i[0].upper, 0.25);
  // One resample: both ends are its mean, which lies between the smallest and largest value.
  BootstrapOptions one;
  one.resamples = 1;
  const std::vector<Interval> j = BootstrapMeans({{0, 1}}, one);
  EXPECT_EQ(j[0].lower, j[0].upper);
  EXPECT_TRUE(j[0].lower == 0 || j[0].lower == 0.5 || j[0].lower == 1) << j[0].lower;
  EXPECT_THAT(ValidateBootstrap(BootstrapOptions{0, 1, 0.95}),
              StatusIs(StatusCode::kInvalidArgument, "bootstrap: resamples must be >= 1, got 0"));
  EXPECT_THAT(ValidateBootstrap(BootstrapOptions{10, 1, 1.0}),
              StatusIs(StatusCode::kInvalidArgument, "level must be in (0, 1)"));
}

TEST(RankingTest, SummaryMeansChanceAndPerLabel) {
  const std::vector<QueryRanking> rankings = {MeasureRanking({true, false, false}),
                                              MeasureRanking({false, false, true}),
                                              MeasureRanking({false, true, true})};
  const std::vector<QueryRanking> chance = {ChanceRanking(3, 1), ChanceRanking(3, 1),
                                            ChanceRanking(3, 2)};
  const RankingSummary s = SummarizeRankings(rankings, chance, {"a", "a", "b"}, BootstrapOptions{});
  EXPECT_EQ(s.queries, 3);
  // APs: 1, 1/3, (1/2 + 2/3) / 2 = 7/12. Mean (12 + 4 + 7) / 36 = 23/36.
  EXPECT_NEAR(s.mean[kAveragePrecision], 23.0 / 36, kTol);
  EXPECT_NEAR(s.mean[kPrecisionAt1], 1.0 / 3, kTol);
  // Chance of AP: 11/18, 11/18, and N = 3, R = 2: (H_3 + (1/2)(3 - H_3)) / 3 = 29/36.
  EXPECT_NEAR(s.chance[kAveragePrecision], (11.0 / 18 + 11.0 / 18 + 29.0 / 36) / 3, kTol);
  ASSERT_EQ(s.per_label.size(), 2u);
  EXPECT_EQ(s.per_label[0].label, "a");
  EXPECT_EQ(s.per_label[0].queries, 2);
  EXPECT_NEAR(s.per_label[0].mean.values[kAveragePrecision], 2.0 / 3, kTol);
  EXPECT_NEAR(s.per_label[1].mean.values[kAveragePrecision], 7.0 / 12, kTol);
  EXPECT_NEAR(s.per_label[1].chance.values[kAveragePrecision], 29.0 / 36, kTol);
  EXPECT_NEAR(s.per_label[1].mean_relevant, 2.0, kTol);
  for (int m = 0; m < kRankingMeasures; ++m) {
    EXPECT_LE(s.interval[m].lower, s.mean[m] + kTol) << m;
    EXPECT_GE(s.interval[m].upper, s.mean[m] - kTol) << m;
  }
}

// Six motions, labels a and b once in each of three folds (key values s1, s2, s3). Config 0
// ranks a query's own label first for the queries of s1 (motions 0, 1) and last for the others;
// config 1 the opposite. Scores: +1 own label ranked first, -1 ranked last, 0 the other label.
ScoreTable Table(int config) {
  const std::vector<std::string> labels = {"a", "b", "a", "b", "a", "b"};
  ScoreTable t;
  for (int i = 0; i < 6; ++i) {
    t.queries.push_back(i);
    const bool good = (i < 2) == (config == 0);
    std::vector<double> row(6, 0.0);
    for (int j = 0; j < 6; ++j) {
      if (j != i && labels[j] == labels[i]) row[j] = good ? 1 : -1;
    }
    t.scores.push_back(row);
  }
  return t;
}

TEST(CrossValidateTest, HandMadeSetChoosesOnTheOtherFolds) {
  const std::vector<std::string> labels = {"a", "b", "a", "b", "a", "b"};
  const std::vector<std::string> folds = {"s1", "s1", "s2", "s2", "s3", "s3"};
  const ScoreTable t0 = Table(0), t1 = Table(1);
  // Held out s1: the training queries 2-5 rank 3 motions, one relevant: config 0 puts it last
  // (AP 1/3), config 1 first (AP 1): config 1 is chosen, and on s1's queries it ranks their two
  // relevant motions last of 5: AP (1/4 + 2/5) / 2 = 13/40 (config 0 would give 1).
  // Held out s2: training queries 0, 1 (config 0 good) and 4, 5 (bad): 2/3 for either config,
  // a tie: the first, config 0, is chosen, bad on s2's queries: 13/40. Held out s3 the same.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CrossValidation cv,
                               CrossValidate(labels, folds, 0, {&t0, &t1}, BootstrapOptions{}));
  ASSERT_EQ(cv.folds.size(), 3u);
  EXPECT_THAT(cv.folds[0].values, ElementsAre("s1"));
  EXPECT_EQ(cv.folds[0].chosen, 1);
  EXPECT_EQ(cv.folds[1].chosen, 0);
  EXPECT_EQ(cv.folds[2].chosen, 0);
  EXPECT_NEAR(cv.folds[0].train_map[0], 1.0 / 3, kTol);
  EXPECT_NEAR(cv.folds[0].train_map[1], 1.0, kTol);
  EXPECT_THAT(cv.folds[0].train_queries, ElementsAre(4, 4));
  EXPECT_NEAR(cv.folds[0].held_out_map[0], 1.0, kTol);
  EXPECT_NEAR(cv.folds[0].held_out_map[1], 13.0 / 40, kTol);
  EXPECT_NEAR(cv.folds[1].train_map[0], 2.0 / 3, kTol);
  EXPECT_NEAR(cv.folds[1].train_map[1], 2.0 / 3, kTol);
  EXPECT_EQ(cv.folds[1].held_out_queries, 2);
  EXPECT_THAT(cv.held_out_queries, ElementsAre(0, 1, 2, 3, 4, 5));
  EXPECT_EQ(cv.summary.queries, 6);
  EXPECT_NEAR(cv.summary.mean[kAveragePrecision], 13.0 / 40, kTol);
  EXPECT_NEAR(cv.summary.mean[kPrecisionAt1], 0.0, kTol);
  // Every held-out query ranks 5 motions with 2 relevant: chance AP (H_5 + (1/4)(5 - H_5)) / 5.
  const double h5 = 1 + 1.0 / 2 + 1.0 / 3 + 1.0 / 4 + 1.0 / 5;
  EXPECT_NEAR(cv.summary.chance[kAveragePrecision], (h5 + (5 - h5) / 4) / 5, kTol);

  // Two folds: the sorted values dealt in turn, {s1, s3} and {s2}; held out {s1, s3}, fold s2
  // alone holds one a and one b, so no training query: an error naming the fold's values.
  EXPECT_THAT(CrossValidate(labels, folds, 2, {&t0, &t1}, BootstrapOptions{}),
              StatusIs(StatusCode::kInvalidArgument,
                       "folds: fold 0 (s1, s3): the other folds hold no query"));
  // Four styles dealt into two folds {s1, s3}, {s2, s4}: each fold trains on the other's two.
  std::vector<std::string> labels8 = labels, folds8 = {"s1", "s1", "s2", "s2", "s3", "s3"};
  labels8.insert(labels8.end(), {"a", "b"});
  folds8.insert(folds8.end(), {"s4", "s4"});
  ScoreTable eight;
  for (int i = 0; i < 8; ++i) {
    eight.queries.push_back(i);
    eight.scores.push_back(std::vector<double>(8, 0.0));
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CrossValidation two,
                               CrossValidate(labels8, folds8, 2, {&eight}, BootstrapOptions{}));
  ASSERT_EQ(two.folds.size(), 2u);
  EXPECT_THAT(two.folds[0].values, ElementsAre("s1", "s3"));
  EXPECT_THAT(two.folds[1].values, ElementsAre("s2", "s4"));
  EXPECT_THAT(two.folds[0].train_queries, ElementsAre(4));  // motions 2, 3, 6, 7
  EXPECT_THAT(two.held_out_queries, ElementsAre(0, 1, 2, 3, 4, 5, 6, 7));
}

TEST(CrossValidateTest, Errors) {
  const std::vector<std::string> labels = {"a", "b", "a", "b", "a", "b"};
  const std::vector<std::string> folds = {"s1", "s1", "s2", "s2", "s3", "s3"};
  const ScoreTable t0 = Table(0);
  EXPECT_THAT(CrossValidate(labels, folds, 0, {}, BootstrapOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "folds: no configuration"));
  EXPECT_THAT(CrossValidate(labels, folds, 1, {&t0}, BootstrapOptions{}),
              StatusIs(StatusCode::kInvalidArgument,
                       "folds: need at least 2 folds, the key has 3 value(s)"));
  EXPECT_THAT(CrossValidate(labels, folds, 4, {&t0}, BootstrapOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "fold count 4 for 3 values"));
  // Score rows of another length than the motions.
  EXPECT_THAT(
      CrossValidate({"a", "b", "a", "b"}, {"s1", "s1", "s2", "s2"}, 0, {&t0}, BootstrapOptions{}),
      StatusIs(StatusCode::kInvalidArgument, "folds: a score row has 6 entries"));
  // Held out s1, fold s2 holds one a and one b: no training query has a partner of its label.
  ScoreTable four;
  four.queries = {0, 1, 2, 3};
  four.scores.assign(4, std::vector<double>(4, 0.0));
  EXPECT_THAT(
      CrossValidate({"a", "b", "a", "b"}, {"s1", "s1", "s2", "s2"}, 0, {&four}, BootstrapOptions{}),
      StatusIs(StatusCode::kInvalidArgument,
               "folds: fold 0 (s1): the other folds hold no query with another motion "
               "of its label"));
}

}  // namespace
}  // namespace mocapdb::engine
