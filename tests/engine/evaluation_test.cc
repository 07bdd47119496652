// Tests for engine/evaluation.h: Experiment 1 on hand-checked 1-D sets (exact accuracy, ties,
// confusions, per-label figures), composites (construction, determinism by seed, no query inside
// a composite, planted exact copies found by every measure among several composites, so that a
// scorer blind to the sequences fails, the strict criterion and the chance levels on a
// hand-checked case), thread-count independence on generated sets, and the error cases with
// their text.
#include "engine/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;

// A motion whose poses and features are the same rows (frames 0..n-1).
LabelledMotion FromRows(const FeatureMatrix& rows, const std::string& label) {
  LabelledMotion m;
  m.prepared.poses = MakeSequence(rows, 30);
  m.prepared.features = MakeSequence(rows, 30);
  m.label = label;
  return m;
}

// A constant 1-D motion of `frames` frames.
LabelledMotion Constant(float value, const std::string& label, int frames = 4) {
  return FromRows(FeatureMatrix::Constant(frames, 1, value), label);
}

// A random walk of `frames` x `dims`, seeded.
FeatureMatrix RandomWalk(int frames, int dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> step(0.0f, 1.0f);
  FeatureMatrix m(frames, dims);
  for (int d = 0; d < dims; ++d) m(0, d) = 5.0f * step(rng);
  for (int f = 1; f < frames; ++f) {
    for (int d = 0; d < dims; ++d) m(f, d) = m(f - 1, d) + step(rng);
  }
  return m;
}

// `per_label` noisy variants of `labels` random prototypes, lengths 20-40.
std::vector<LabelledMotion> Generated(int labels, int per_label, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.8f);
  std::vector<LabelledMotion> out;
  for (int l = 0; l < labels; ++l) {
    const FeatureMatrix prototype = RandomWalk(30, 4, seed * 100 + l);
    for (int k = 0; k < per_label; ++k) {
      const int frames = 20 + static_cast<int>(rng() % 21);
      FeatureMatrix m(frames, 4);
      for (int f = 0; f < frames; ++f) {
        const int src = f * 29 / (frames - 1);
        for (int d = 0; d < 4; ++d) m(f, d) = prototype(src, d) + noise(rng);
      }
      out.push_back(FromRows(m, "label" + std::to_string(l)));
    }
  }
  return out;
}

// DTW score = -(mean distance): on constant 1-D motions of equal length, -|a - b|.
TEST(LeaveOneOutTest, HandCheckedNearestNeighbours) {
  // 0: x 0.0   1: x 0.1   2: y 1.0   3: y 5.0   4: z 0.2 (a singleton: candidate, not query)
  // 0 -> 1 (0.1, right); 1 -> 0 (0.1 ties with 4; the lower index wins, right);
  // 2 -> 4 (0.8, wrong: y -> z); 3 -> 2 (4.0, right).
  const std::vector<LabelledMotion> motions = {Constant(0.0f, "x"), Constant(0.1f, "x"),
                                               Constant(1.0f, "y"), Constant(5.0f, "y"),
                                               Constant(0.2f, "z")};
  ExperimentOptions options;
  options.threads = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r, LeaveOneOut(Measure::kDtw, motions, options));
  EXPECT_EQ(r.measure, Measure::kDtw);
  EXPECT_THAT(r.query_indices, ElementsAre(0, 1, 2, 3));
  EXPECT_THAT(r.predictions, ElementsAre(1, 0, 4, 2));
  EXPECT_THAT(r.predicted_motions, ElementsAre(1, 0, 4, 2));
  EXPECT_THAT(r.right, ElementsAre(true, true, false, true));
  EXPECT_EQ(r.queries, 4);
  EXPECT_EQ(r.correct, 3);
  EXPECT_DOUBLE_EQ(r.accuracy, 0.75);
  EXPECT_EQ(r.pairs, 16);  // 4 queries x 4 other motions
  EXPECT_GE(r.us_per_pair, 0.0);
  EXPECT_THAT(r.confusions, ElementsAre(Confusion{"y", "z", 1}));
  ASSERT_EQ(r.per_label.size(), 2u);
  EXPECT_EQ(r.per_label[0].label, "x");
  EXPECT_EQ(r.per_label[0].correct, 2);
  EXPECT_DOUBLE_EQ(r.per_label[0].accuracy, 1.0);
  EXPECT_EQ(r.per_label[1].label, "y");
  EXPECT_EQ(r.per_label[1].queries, 2);
  EXPECT_DOUBLE_EQ(r.per_label[1].accuracy, 0.5);
}

// The same set's rankings (DTW distances -|a - b|, ties by the lower index):
// 0 (x 0.0): 1 (0.1), 4 (0.2), 2 (1.0), 3 (5.0): relevance 1 0 0 0, AP 1;
// 1 (x 0.1): 0 and 4 tie at 0.1, 0 first: 1 0 0 0, AP 1;
// 2 (y 1.0): 4 (0.8), 1 (0.9), 0 (1.0), 3 (4.0): 0 0 0 1, AP 1/4, P@5 = 1/5, R@1 = 0;
// 3 (y 5.0): 2 (4.0), 4 (4.8), 1 (4.9), 0 (5.0): 1 0 0 0, AP 1.
// mAP = 13/16; P@1 = 3/4 = the accuracy; P@5 = 1/5 for every query. Chance (N = 4, R = 1 for
// all): AP H_4 / 4 = 25/48, P@1 1/4, P@5 4/20, R@5 1, NDCG (1 + 1/log2 3 + 1/2 + 1/log2 5) / 4.
TEST(LeaveOneOutTest, RankedListsHandChecked) {
  const std::vector<LabelledMotion> motions = {Constant(0.0f, "x"), Constant(0.1f, "x"),
                                               Constant(1.0f, "y"), Constant(5.0f, "y"),
                                               Constant(0.2f, "z")};
  ExperimentOptions options;
  options.threads = 1;
  options.keep_scores = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r, LeaveOneOut(Measure::kDtw, motions, options));
  ASSERT_EQ(r.rankings.size(), 4u);
  EXPECT_NEAR(r.rankings[0].values[kAveragePrecision], 1.0, 1e-12);
  EXPECT_NEAR(r.rankings[2].values[kAveragePrecision], 0.25, 1e-12);
  EXPECT_NEAR(r.rankings[2].values[kRecallAt1], 0.0, 1e-12);
  EXPECT_NEAR(r.rankings[2].values[kRecallAt5], 1.0, 1e-12);
  EXPECT_EQ(r.ranking.queries, 4);
  EXPECT_NEAR(r.ranking.mean[kAveragePrecision], 13.0 / 16, 1e-12);
  EXPECT_DOUBLE_EQ(r.ranking.mean[kPrecisionAt1], r.accuracy);
  EXPECT_NEAR(r.ranking.mean[kPrecisionAt5], 0.2, 1e-12);
  EXPECT_NEAR(r.ranking.chance[kAveragePrecision], 25.0 / 48, 1e-12);
  EXPECT_NEAR(r.ranking.chance[kPrecisionAt1], 0.25, 1e-12);
  EXPECT_NEAR(r.ranking.chance[kPrecisionAt5], 0.2, 1e-12);
  EXPECT_NEAR(r.ranking.chance[kRecallAt5], 1.0, 1e-12);
  EXPECT_NEAR(r.ranking.chance[kNdcgAt10], (1 + 1 / std::log2(3.0) + 0.5 + 1 / std::log2(5.0)) / 4,
              1e-12);
  ASSERT_EQ(r.ranking.per_label.size(), 2u);
  EXPECT_NEAR(r.ranking.per_label[0].mean.values[kAveragePrecision], 1.0, 1e-12);    // x
  EXPECT_NEAR(r.ranking.per_label[1].mean.values[kAveragePrecision], 0.625, 1e-12);  // y
  for (int m = 0; m < kRankingMeasures; ++m) {
    EXPECT_LE(r.ranking.interval[m].lower, r.ranking.mean[m] + 1e-12) << m;
    EXPECT_GE(r.ranking.interval[m].upper, r.ranking.mean[m] - 1e-12) << m;
  }
  // The kept scores: one row per query, -|a - b| for the others, NaN for itself.
  EXPECT_THAT(r.scores.queries, ElementsAre(0, 1, 2, 3));
  ASSERT_EQ(r.scores.scores.size(), 4u);
  EXPECT_TRUE(std::isnan(r.scores.scores[2][2]));
  EXPECT_NEAR(r.scores.scores[2][3], -4.0, 1e-6);
  // Without keep_scores, none are kept.
  options.keep_scores = false;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult lean, LeaveOneOut(Measure::kDtw, motions, options));
  EXPECT_TRUE(lean.scores.scores.empty());
  EXPECT_DOUBLE_EQ(lean.ranking.mean[kAveragePrecision], r.ranking.mean[kAveragePrecision]);
}

TEST(LeaveOneOutTest, ConfusionsSortedByCountAndCapped) {
  // Two a's far from each other and each next to a b; the b's are next to the a's too.
  // 0 a 0.0 -> 2 (b 0.05); 1 a 10 -> 3 (b 10.05); 2 b 0.05 -> 0 (a); 3 b 10.05 -> 1 (a).
  const std::vector<LabelledMotion> motions = {Constant(0.0f, "a"), Constant(10.0f, "a"),
                                               Constant(0.05f, "b"), Constant(10.05f, "b")};
  ExperimentOptions options;
  options.max_confusions = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r, LeaveOneOut(Measure::kDtw, motions, options));
  EXPECT_EQ(r.correct, 0);
  EXPECT_DOUBLE_EQ(r.accuracy, 0.0);
  // a->b 2 and b->a 2 tie on count: sorted by truth text, then capped at one.
  EXPECT_THAT(r.confusions, ElementsAre(Confusion{"a", "b", 2}));
}

TEST(LeaveOneOutTest, ResultsDoNotDependOnThreads) {
  const std::vector<LabelledMotion> motions = Generated(5, 6, 7);
  for (Measure measure : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    ExperimentOptions one;
    one.threads = 1;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult serial, LeaveOneOut(measure, motions, one));
    for (int threads : {0, 2, 3}) {
      ExperimentOptions many;
      many.threads = threads;
      MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult parallel, LeaveOneOut(measure, motions, many));
      EXPECT_EQ(parallel.predictions, serial.predictions) << MeasureName(measure);
      EXPECT_EQ(parallel.correct, serial.correct);
      EXPECT_EQ(parallel.confusions, serial.confusions);
    }
    // The generated labels are well separated: every measure should get most of them.
    EXPECT_GE(serial.accuracy, 0.8) << MeasureName(measure);
    EXPECT_EQ(serial.queries, 30);
  }
}

TEST(LeaveOneOutTest, Errors) {
  const std::vector<LabelledMotion> singletons = {Constant(0, "a"), Constant(1, "b")};
  EXPECT_THAT(LeaveOneOut(Measure::kDtw, singletons, {}),
              StatusIs(StatusCode::kInvalidArgument,
                       "leave-one-out: no label has 2 or more motions (2 motions, 2 labels)"));
  std::vector<LabelledMotion> mixed = {Constant(0, "a"), Constant(1, "a")};
  mixed.push_back(FromRows(FeatureMatrix::Zero(3, 2), "a"));
  EXPECT_THAT(LeaveOneOut(Measure::kDtw, mixed, {}),
              StatusIs(StatusCode::kInvalidArgument,
                       "leave-one-out: motion 2 has 2 dimensions, motion 0 has 1"));
}

TEST(CompositeTest, ConcatenateRenumbersFrames) {
  LabelledMotion a = Constant(1.0f, "a", 3);
  LabelledMotion b = Constant(2.0f, "b", 2);
  // Features at keypoints 0 and 2 of a.
  a.prepared.features.features = FeatureMatrix::Constant(2, 1, 1.0f);
  a.prepared.features.frames = {0, 2};
  ComputeNorms(&a.prepared.features);
  const std::vector<LabelledMotion> motions = {a, b};
  const Composite c = Concatenate(motions, {1, 0});
  EXPECT_THAT(c.parts, ElementsAre(1, 0));
  EXPECT_THAT(c.starts, ElementsAre(0, 2));
  EXPECT_EQ(c.prepared.poses.source_frames, 5);
  EXPECT_THAT(c.prepared.poses.frames, ElementsAre(0, 1, 2, 3, 4));
  EXPECT_THAT(
      std::vector<float>(c.prepared.poses.features.data(), c.prepared.poses.features.data() + 5),
      ElementsAre(2, 2, 1, 1, 1));
  EXPECT_FLOAT_EQ(c.prepared.poses.norms[0], 2.0f);
  EXPECT_EQ(c.prepared.features.source_frames, 5);
  EXPECT_THAT(c.prepared.features.frames, ElementsAre(0, 1, 2, 4));
  EXPECT_EQ(c.prepared.poses.frame_rate_hz, 30);
}

TEST(CompositeTest, BuiltDeterministicallyWithoutSharingMotions) {
  const std::vector<LabelledMotion> motions = Generated(6, 4, 3);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> first, BuildComposites(motions, 5, 42));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> again, BuildComposites(motions, 5, 42));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> other, BuildComposites(motions, 5, 43));
  ASSERT_EQ(first.size(), 5u);
  std::vector<std::vector<int>> parts_first, parts_again, parts_other;
  for (const Composite& c : first) parts_first.push_back(c.parts);
  for (const Composite& c : again) parts_again.push_back(c.parts);
  for (const Composite& c : other) parts_other.push_back(c.parts);
  EXPECT_EQ(parts_first, parts_again);
  EXPECT_NE(parts_first, parts_other);
  std::set<int> used;
  std::map<std::string, int> used_per_label;
  for (const Composite& c : first) {
    ASSERT_EQ(c.parts.size(), 3u);
    std::set<std::string> labels;
    int frames = 0;
    for (int p : c.parts) {
      EXPECT_TRUE(used.insert(p).second) << "motion " << p << " in two composites";
      labels.insert(motions[p].label);
      ++used_per_label[motions[p].label];
      frames += motions[p].prepared.poses.source_frames;
    }
    EXPECT_EQ(labels.size(), 3u);
    EXPECT_EQ(c.prepared.poses.source_frames, frames);
  }
  // Every label keeps a motion outside the composites (4 per label, at most 3 used).
  for (const auto& [label, count] : used_per_label) EXPECT_LE(count, 3) << label;
}

TEST(CompositeTest, NoQueryInsideAComposite) {
  const std::vector<LabelledMotion> motions = Generated(6, 4, 5);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> composites, BuildComposites(motions, 4, 9));
  ExperimentOptions options;
  options.partial = {PartialMode::kSlidingWindow, 5};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r,
                               CompositeExperiment(Measure::kAltk, motions, composites, options));
  std::set<int> inside;
  std::set<std::string> labels;
  for (const Composite& c : composites) {
    for (int p : c.parts) {
      inside.insert(p);
      labels.insert(motions[p].label);
    }
  }
  int expected_queries = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    if (!inside.count(static_cast<int>(i)) && labels.count(motions[i].label)) ++expected_queries;
  }
  EXPECT_EQ(r.queries, expected_queries);
  EXPECT_EQ(r.pairs, static_cast<int64_t>(expected_queries) * 4);
  for (int q : r.query_indices) EXPECT_EQ(inside.count(q), 0u) << "query " << q;
  for (int p : r.predictions) EXPECT_TRUE(p >= 0 && p < 4);
}

TEST(CompositeTest, IntervalsAreTheBootstrapOfThePerQueryFigures) {
  // Issue 21: Experiment 2's intervals are BootstrapMeans of the per-query columns (right,
  // strict, overlap frames and fraction) on the same draws, so they equal a direct call and
  // hold the means.
  const std::vector<LabelledMotion> motions = Generated(6, 4, 5);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> composites, BuildComposites(motions, 4, 9));
  ExperimentOptions options;
  options.partial = {PartialMode::kSlidingWindow, 5};
  options.bootstrap.resamples = 200;
  options.bootstrap.seed = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r,
                               CompositeExperiment(Measure::kAltk, motions, composites, options));
  ASSERT_GT(r.queries, 0);
  std::vector<std::vector<double>> columns(4);
  for (int q = 0; q < r.queries; ++q) {
    columns[0].push_back(r.right[q]);
    columns[1].push_back(r.strict_right[q]);
    columns[2].push_back(r.overlap_frames[q]);
    columns[3].push_back(r.overlap_fraction[q]);
  }
  const std::vector<Interval> expected = BootstrapMeans(columns, options.bootstrap);
  EXPECT_EQ(r.accuracy_interval.lower, expected[0].lower);
  EXPECT_EQ(r.accuracy_interval.upper, expected[0].upper);
  EXPECT_EQ(r.strict_interval.lower, expected[1].lower);
  EXPECT_EQ(r.overlap_frames_interval.upper, expected[2].upper);
  EXPECT_EQ(r.overlap_fraction_interval.lower, expected[3].lower);
  EXPECT_LE(r.accuracy_interval.lower, r.accuracy);
  EXPECT_GE(r.accuracy_interval.upper, r.accuracy);
  EXPECT_LE(r.overlap_frames_interval.lower, r.mean_overlap_frames);
  EXPECT_GE(r.overlap_frames_interval.upper, r.mean_overlap_frames);
  // A bad bootstrap is refused, as for Experiment 1.
  options.bootstrap.resamples = 0;
  EXPECT_FALSE(CompositeExperiment(Measure::kAltk, motions, composites, options).ok());
}

TEST(CompositeTest, PlantedExactCopyIsFound) {
  // Motion 6 is an exact copy of motion 2, which sits in the middle of composite 1.
  std::vector<LabelledMotion> motions;
  for (int i = 0; i < 6; ++i) {
    motions.push_back(FromRows(RandomWalk(25 + i, 3, 50 + i), "l" + std::to_string(i)));
  }
  motions.push_back(motions[2]);
  const std::vector<Composite> composites = {Concatenate(motions, {0, 1, 3}),
                                             Concatenate(motions, {4, 2, 5})};
  for (Measure measure : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    for (PartialMode mode : {PartialMode::kSlidingWindow, PartialMode::kSubsequence}) {
      ExperimentOptions options;
      options.partial = {mode, 1};
      MOCAPDB_ASSERT_OK_AND_ASSIGN(
          ExperimentResult r, CompositeExperiment(Measure(measure), motions, composites, options));
      EXPECT_THAT(r.query_indices, ElementsAre(6)) << MeasureName(measure);
      EXPECT_THAT(r.predictions, ElementsAre(1)) << MeasureName(measure);
      // The planted copy's segment lies in the middle part, motion 2 itself.
      EXPECT_THAT(r.predicted_motions, ElementsAre(2)) << MeasureName(measure);
      EXPECT_THAT(r.right, ElementsAre(true)) << MeasureName(measure);
      EXPECT_EQ(r.correct, 1);
      EXPECT_TRUE(r.confusions.empty());
    }
  }
}

// Issue 16: three composites, and each query (an exact copy of a part) has its label in exactly
// one of them, at a different index each time, and at a different position in its composite
// (middle, last, first). Every measure in both modes must name each query's composite, part and
// segment; a scorer that ignores the sequences (a constant score picks composite 0 for every
// query, with its first segment) gets 1 of 3 right and none strictly right, and a random one
// gets all three right with probability 1/27.
TEST(CompositeTest, SeveralCompositesEachQueryFindsItsOwn) {
  std::vector<LabelledMotion> motions;
  for (int i = 0; i < 9; ++i) {
    motions.push_back(FromRows(RandomWalk(25 + i, 3, 70 + i), "l" + std::to_string(i)));
  }
  motions.push_back(motions[1]);  // 9: middle of composite 0
  motions.push_back(motions[5]);  // 10: last part of composite 1
  motions.push_back(motions[6]);  // 11: first part of composite 2
  const std::vector<Composite> composites = {Concatenate(motions, {0, 1, 2}),
                                             Concatenate(motions, {3, 4, 5}),
                                             Concatenate(motions, {6, 7, 8})};
  for (Measure measure : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    for (PartialMode mode : {PartialMode::kSlidingWindow, PartialMode::kSubsequence}) {
      ExperimentOptions options;
      options.partial = {mode, 1};
      MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r,
                                   CompositeExperiment(measure, motions, composites, options));
      const std::string what =
          std::string(MeasureName(measure)) + (mode == PartialMode::kSubsequence ? " sub" : " win");
      EXPECT_THAT(r.query_indices, ElementsAre(9, 10, 11)) << what;
      EXPECT_THAT(r.predictions, ElementsAre(0, 1, 2)) << what;
      EXPECT_THAT(r.predicted_motions, ElementsAre(1, 5, 6)) << what;
      EXPECT_THAT(r.right, ElementsAre(true, true, true)) << what;
      EXPECT_THAT(r.strict_right, ElementsAre(true, true, true)) << what;
      EXPECT_EQ(r.correct, 3) << what;
      EXPECT_EQ(r.strict_correct, 3) << what;
      // Each label is in one composite of three.
      EXPECT_DOUBLE_EQ(r.chance_accuracy, 1.0 / 3) << what;
      EXPECT_GT(r.strict_chance_accuracy, 0.0) << what;
      EXPECT_LT(r.strict_chance_accuracy, r.chance_accuracy) << what;
    }
  }
}

// Issue 16: the strict criterion and both chance levels on a hand-checked case (DTW, window slide
// 1, constant 1-D motions: a window's DTW score is minus its mean distance per path cell).
//   composite 0: d (6 frames at 100), e (6 at 110), f (2 at 120)   frames 0-5, 6-11, 12-13
//   composite 1: a (6 at 0), b (2 at 10), c (6 at 20)              frames 0-5, 6-7, 8-13
//   composite 2: g (4 at 200), a (4 at 0), h (4 at 220)            frames 0-3, 4-7, 8-11
// Queries: qa (label a, 4 frames at 0): exact in composite 1 at 0-3 (the earliest of the exact
// windows; composite 2's exact window ties and loses to the lower index): right, strictly right.
// qb (label b, 6 frames at 10): composite 1 (its windows cost 10 per cell off b, every other
// window more), right, but no 6 frames lie mostly inside b's 2: not strictly right.
// qd (label d, 4 frames at 10): composite 1 near b (mean cost < 10; composite 2's frames at 0 cost
// 10, d's 90): wrong. A constant scorer would answer composite 0 for all: only qd right.
// Chance: qa's label is in 2 of 3 composites, qb's and qd's in 1: (2/3 + 1/3 + 1/3) / 3 = 4/9.
// Strict chance: of a 4-frame segment's 11 starts in a 14-frame composite, 4 (0-3) put 3 or more
// frames in frames 0-5; of its 9 starts in composite 2, 3 (3-5) put 3 or more in frames 4-7;
// 6 frames are never mostly inside 2: qa (4/11 + 3/9) / 3 = 23/99, qb 0, qd (4/11) / 3 = 4/33;
// mean (23/99 + 0 + 12/99) / 3 = 35/297.
TEST(CompositeTest, StrictCriterionAndChanceLevelsHandChecked) {
  const std::vector<LabelledMotion> motions = {
      Constant(100, "d", 6), Constant(110, "e", 6), Constant(120, "f", 2),  // 0-2
      Constant(0, "a", 6),   Constant(10, "b", 2),  Constant(20, "c", 6),   // 3-5
      Constant(200, "g", 4), Constant(0, "a", 4),   Constant(220, "h", 4),  // 6-8
      Constant(0, "a", 4),   Constant(10, "b", 6),  Constant(10, "d", 4)};  // 9-11: queries
  const std::vector<Composite> composites = {Concatenate(motions, {0, 1, 2}),
                                             Concatenate(motions, {3, 4, 5}),
                                             Concatenate(motions, {6, 7, 8})};
  ExperimentOptions options;
  options.partial = {PartialMode::kSlidingWindow, 1};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r,
                               CompositeExperiment(Measure::kDtw, motions, composites, options));
  EXPECT_THAT(r.query_indices, ElementsAre(9, 10, 11));
  EXPECT_THAT(r.predictions, ElementsAre(1, 1, 1));
  EXPECT_EQ(r.predicted_motions[0], 3);  // qa's segment 0-3 lies in a
  EXPECT_THAT(r.right, ElementsAre(true, true, false));
  EXPECT_THAT(r.strict_right, ElementsAre(true, false, false));
  EXPECT_EQ(r.correct, 2);
  EXPECT_EQ(r.strict_correct, 1);
  EXPECT_DOUBLE_EQ(r.accuracy, 2.0 / 3);
  EXPECT_DOUBLE_EQ(r.strict_accuracy, 1.0 / 3);
  EXPECT_NEAR(r.chance_accuracy, 4.0 / 9, 1e-12);
  EXPECT_NEAR(r.strict_chance_accuracy, 35.0 / 297, 1e-12);
  // Overlap with the true clip's span: qa's segment 0-3 lies in a (frames 0-5 of composite 1):
  // 4 frames, 4/6 of a; every best window of qb holds both frames of b (6-7): 2 frames, all of
  // b; qd's composite holds no d: 0. Means (4 + 2 + 0) / 3 = 2 frames, (2/3 + 1 + 0) / 3 = 5/9.
  EXPECT_THAT(r.overlap_frames, ElementsAre(4, 2, 0));
  EXPECT_NEAR(r.overlap_fraction[0], 4.0 / 6, 1e-12);
  EXPECT_NEAR(r.overlap_fraction[1], 1.0, 1e-12);
  EXPECT_EQ(r.overlap_fraction[2], 0.0);
  EXPECT_NEAR(r.mean_overlap_frames, 2.0, 1e-12);
  EXPECT_NEAR(r.mean_overlap_fraction, 5.0 / 9, 1e-12);
}

TEST(CompositeTest, ResultsDoNotDependOnThreads) {
  const std::vector<LabelledMotion> motions = Generated(6, 5, 11);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> composites, BuildComposites(motions, 5, 1));
  for (Measure measure : {Measure::kAltk, Measure::kDtw}) {
    ExperimentOptions one;
    one.threads = 1;
    one.partial = {PartialMode::kSlidingWindow, 4};
    ExperimentOptions many = one;
    many.threads = 0;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult a,
                                 CompositeExperiment(measure, motions, composites, one));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult b,
                                 CompositeExperiment(measure, motions, composites, many));
    EXPECT_EQ(a.predictions, b.predictions);
    EXPECT_EQ(a.correct, b.correct);
    EXPECT_EQ(a.confusions, b.confusions);
  }
}

TEST(CompositeTest, QueryLongerThanEveryCompositeIsScoredWhole) {
  std::vector<LabelledMotion> motions = {Constant(0, "a", 3), Constant(1, "b", 3),
                                         Constant(2, "c", 3), Constant(0, "a", 20)};
  const std::vector<Composite> composites = {Concatenate(motions, {0, 1, 2})};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult r,
                               CompositeExperiment(Measure::kDtw, motions, composites, {}));
  EXPECT_THAT(r.query_indices, ElementsAre(3));
  EXPECT_EQ(r.correct, 1);
  // The segment is the whole composite (9 frames): a's 3 are not most of it. A random choice
  // of the one composite is right; its one "segment" is never strictly right.
  EXPECT_THAT(r.strict_right, ElementsAre(false));
  EXPECT_DOUBLE_EQ(r.chance_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(r.strict_chance_accuracy, 0.0);
}

TEST(CompositeTest, Errors) {
  const std::vector<LabelledMotion> motions = Generated(3, 2, 1);
  EXPECT_THAT(BuildComposites(motions, 0, 1),
              StatusIs(StatusCode::kInvalidArgument, "composites: count must be >= 1"));
  // Three labels of two motions: one composite uses one of each, then no label can give more.
  EXPECT_THAT(BuildComposites(motions, 2, 1),
              StatusIs(StatusCode::kInvalidArgument, "composites: only built 1 of 2"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> one, BuildComposites(motions, 1, 1));
  ExperimentOptions bad;
  bad.partial = {PartialMode::kSlidingWindow, 0};
  EXPECT_THAT(CompositeExperiment(Measure::kAltk, motions, one, bad),
              StatusIs(StatusCode::kInvalidArgument, "slide must be > 0, got 0"));
  // Every motion of the composites' labels inside: nothing left to query.
  const std::vector<LabelledMotion> three = {Constant(0, "a"), Constant(1, "b"), Constant(2, "c")};
  const std::vector<Composite> all = {Concatenate(three, {0, 1, 2})};
  EXPECT_THAT(CompositeExperiment(Measure::kDtw, three, all, {}),
              StatusIs(StatusCode::kInvalidArgument, "composites: no query"));
}

TEST(RepeatedCompositeTest, PoolsTheRunsOfEachSeed) {
  const std::vector<LabelledMotion> motions = Generated(6, 5, 11);
  ExperimentOptions options;
  options.partial = {PartialMode::kSlidingWindow, 4};
  options.max_confusions = 100;
  const std::vector<uint64_t> seeds = {3, 1, 2};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      RepeatedExperiment rep,
      RepeatedCompositeExperiment(Measure::kDtw, motions, 5, seeds, options));
  EXPECT_EQ(rep.seeds, seeds);
  ASSERT_EQ(rep.runs.size(), 3u);
  int queries = 0, correct = 0;
  int64_t pairs = 0;
  std::vector<int> predictions;
  std::vector<double> accuracies;
  for (size_t i = 0; i < seeds.size(); ++i) {
    // Each run is the single experiment of its seed.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> composites,
                                 BuildComposites(motions, 5, seeds[i]));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(ExperimentResult one,
                                 CompositeExperiment(Measure::kDtw, motions, composites, options));
    EXPECT_EQ(rep.runs[i].predictions, one.predictions) << seeds[i];
    EXPECT_EQ(rep.runs[i].correct, one.correct) << seeds[i];
    queries += one.queries;
    correct += one.correct;
    pairs += one.pairs;
    predictions.insert(predictions.end(), one.predictions.begin(), one.predictions.end());
    accuracies.push_back(one.accuracy);
  }
  EXPECT_EQ(rep.pooled.queries, queries);
  EXPECT_EQ(rep.pooled.correct, correct);
  EXPECT_EQ(rep.pooled.pairs, pairs);
  EXPECT_DOUBLE_EQ(rep.pooled.accuracy, static_cast<double>(correct) / queries);
  EXPECT_EQ(rep.pooled.predictions, predictions);
  EXPECT_EQ(rep.pooled.right.size(), static_cast<size_t>(queries));
  int confused = 0;
  for (const Confusion& c : rep.pooled.confusions) confused += c.count;
  EXPECT_EQ(confused, queries - correct);
  int per_label = 0;
  for (const LabelAccuracy& l : rep.pooled.per_label) per_label += l.queries;
  EXPECT_EQ(per_label, queries);
  const double mean = (accuracies[0] + accuracies[1] + accuracies[2]) / 3;
  double var = 0;
  for (double a : accuracies) var += (a - mean) * (a - mean) / 3;
  EXPECT_NEAR(rep.mean_accuracy, mean, 1e-12);
  EXPECT_NEAR(rep.sd_accuracy, std::sqrt(var), 1e-9);
  EXPECT_DOUBLE_EQ(rep.min_accuracy, *std::min_element(accuracies.begin(), accuracies.end()));
  EXPECT_DOUBLE_EQ(rep.max_accuracy, *std::max_element(accuracies.begin(), accuracies.end()));
}

TEST(RepeatedCompositeTest, ConstantMotionsAreAlwaysFound) {
  // Labels a, b, c, d of constant motions 0 / 10 / 20 / 100, four motions each; two composites
  // per seed (issue 16: with one, any scorer is right). The queries are the motions outside the
  // composites whose label one holds; DTW with a slide of 1 finds a query's own value, exactly
  // and inside its part, in every composite holding its label, so every run is right and
  // strictly right for every query: mean 1, sd 0. Each seed's draw leaves some query whose label
  // only the second composite holds, which a scorer blind to the sequences (always composite 0)
  // gets wrong.
  std::vector<LabelledMotion> motions;
  const std::vector<std::pair<std::string, float>> labels = {
      {"a", 0}, {"b", 10}, {"c", 20}, {"d", 100}};
  for (const auto& [label, value] : labels) {
    for (int k = 0; k < 4; ++k) motions.push_back(Constant(value, label, 6));
  }
  ExperimentOptions options;
  options.partial = {PartialMode::kSlidingWindow, 1};
  const std::vector<uint64_t> seeds = {1, 3};  // seed 2 draws the same labels twice
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      RepeatedExperiment rep,
      RepeatedCompositeExperiment(Measure::kDtw, motions, 2, seeds, options));
  ASSERT_EQ(rep.runs.size(), seeds.size());
  int queries = 0;
  for (size_t i = 0; i < seeds.size(); ++i) {
    const ExperimentResult& r = rep.runs[i];
    EXPECT_GE(r.queries, 6);  // 16 motions, 6 inside, of 3 or 4 labels
    EXPECT_EQ(r.correct, r.queries);
    EXPECT_EQ(r.strict_correct, r.queries);
    queries += r.queries;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Composite> composites,
                                 BuildComposites(motions, 2, seeds[i]));
    int only_in_second = 0;
    for (int q : r.query_indices) {
      bool in_first = false;
      for (int p : composites[0].parts) in_first = in_first || motions[p].label == motions[q].label;
      only_in_second += !in_first;
    }
    EXPECT_GT(only_in_second, 0) << "seed " << seeds[i] << ": composite 0 would answer all";
    EXPECT_LT(r.chance_accuracy, 1.0) << "seed " << seeds[i];
  }
  EXPECT_EQ(rep.pooled.queries, queries);
  EXPECT_EQ(rep.pooled.strict_correct, queries);
  EXPECT_DOUBLE_EQ(rep.pooled.strict_accuracy, 1.0);
  double weighted_chance = 0;
  for (const ExperimentResult& r : rep.runs) weighted_chance += r.chance_accuracy * r.queries;
  EXPECT_NEAR(rep.pooled.chance_accuracy, weighted_chance / queries, 1e-12);
  // The overlaps, pooled: every run's per-query figures, and the mean over all queries.
  double overlap = 0;
  size_t answers = 0;
  for (const ExperimentResult& r : rep.runs) {
    overlap += r.mean_overlap_fraction * r.queries;
    answers += r.overlap_frames.size();
  }
  EXPECT_EQ(rep.pooled.overlap_frames.size(), answers);
  EXPECT_EQ(rep.pooled.overlap_fraction.size(), answers);
  EXPECT_NEAR(rep.pooled.mean_overlap_fraction, overlap / queries, 1e-12);
  EXPECT_GT(rep.pooled.mean_overlap_fraction, 0.0);
  EXPECT_DOUBLE_EQ(rep.mean_accuracy, 1.0);
  EXPECT_DOUBLE_EQ(rep.sd_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(rep.min_accuracy, 1.0);
  EXPECT_TRUE(rep.pooled.confusions.empty());
}

TEST(RepeatedCompositeTest, Errors) {
  const std::vector<LabelledMotion> motions = Generated(3, 2, 1);
  EXPECT_THAT(RepeatedCompositeExperiment(Measure::kAltk, motions, 1, {}, {}),
              StatusIs(StatusCode::kInvalidArgument, "composites: no seed"));
  // Two composites cannot be built from three labels of two motions: the seed is named.
  EXPECT_THAT(RepeatedCompositeExperiment(Measure::kAltk, motions, 2, {7}, {}),
              StatusIs(StatusCode::kInvalidArgument, "seed 7: composites: only built 1 of 2"));
}

}  // namespace
}  // namespace mocapdb::engine
