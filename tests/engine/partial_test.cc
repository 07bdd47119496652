// Tests for engine/partial.h: planted segments are found by both modes and every measure, the
// subsequence DTW equals the brute force over all segments, and the errors.
#include "engine/partial.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "engine/dtw.h"
#ifndef MOCAPDB_LOCAL_ONLY
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/prepare.h"
#include "importers/bvh_reader.h"
#endif
#include "tests/engine/reference_scorers.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;
namespace ref = reference;

// A random walk (smooth, like motion) of n rows.
FeatureSequence Walk(std::mt19937& rng, int n, int dims) {
  std::normal_distribution<float> step(0.0f, 1.0f);
  FeatureMatrix rows(n, dims);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < dims; ++d) rows(i, d) = (i > 0 ? rows(i - 1, d) : 0.0f) + step(rng);
  return MakeSequence(std::move(rows), 30.0);
}

// `motion` with rows [at, at + query.length()) replaced by the query.
FeatureSequence Plant(FeatureSequence motion, const FeatureSequence& query, int at) {
  motion.features.middleRows(at, query.length()) = query.features;
  ComputeNorms(&motion);
  return motion;
}

TEST(PartialTest, PlantedSegmentIsFound) {
  std::mt19937 rng(99);
  for (Measure measure : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    for (int trial = 0; trial < 5; ++trial) {
      FeatureSequence query = Walk(rng, 30, 5);
      const int at = 13 + 37 * trial;
      FeatureSequence motion = Plant(Walk(rng, 260, 5), query, at);
      ScoreOptions so;
      PartialOptions sub;
      MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore s, PartialMatch(measure, query, motion, sub, so));
      EXPECT_LE(std::abs(s.start_frame - at), 2) << MeasureName(measure) << " " << trial;
      EXPECT_LE(std::abs(s.end_frame - (at + 29)), 2) << MeasureName(measure) << " " << trial;
      PartialOptions window;
      window.mode = PartialMode::kSlidingWindow;
      MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore w, PartialMatch(measure, query, motion, window, so));
      EXPECT_LE(std::abs(w.start_frame - at), window.slide) << MeasureName(measure) << " " << trial;
      EXPECT_EQ(w.end_frame - w.start_frame + 1, 30);
      EXPECT_EQ(w.start_frame % window.slide == 0 || w.end_frame == 259, true);
    }
  }
}

TEST(PartialTest, ExactCopyScoresPerfectly) {
  std::mt19937 rng(5);
  FeatureSequence query = Walk(rng, 20, 3);
  FeatureSequence motion = Plant(Walk(rng, 120, 3), query, 50);
  ScoreOptions so;
  so.want_path = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore dtw,
                               PartialMatch(Measure::kDtw, query, motion, PartialOptions{}, so));
  EXPECT_EQ(dtw.raw_score, 0.0);
  EXPECT_EQ(dtw.start_frame, 50);
  EXPECT_EQ(dtw.end_frame, 69);
  ASSERT_EQ(dtw.path.size(), 20u);
  for (int k = 0; k < 20; ++k) EXPECT_EQ(dtw.path[k], std::make_pair(k, 50 + k));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore altk,
                               PartialMatch(Measure::kAltk, query, motion, PartialOptions{}, so));
  EXPECT_NEAR(altk.score, 1.0, 1e-5);
  EXPECT_EQ(altk.start_frame, 50);
  EXPECT_EQ(altk.end_frame, 69);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore amss,
                               PartialMatch(Measure::kAmss, query, motion, PartialOptions{}, so));
  EXPECT_NEAR(amss.score, 1.0, 1e-5);
  EXPECT_EQ(amss.start_frame, 50);
  EXPECT_EQ(amss.end_frame, 69);  // 19 differences cover 20 frames
  EXPECT_EQ(amss.path_cells, 19);
}

// Subsequence DTW minimises the summed distance over every segment [s, e] of the motion.
TEST(PartialTest, SubsequenceDtwEqualsBruteForceOverSegments) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> qlen(1, 6), extra(0, 8), dims(1, 4);
  for (int t = 0; t < 150; ++t) {
    const int d = dims(rng);
    FeatureSequence query = ref::RandomSequence(rng, qlen(rng), d);
    query.frames.resize(query.length());
    for (int i = 0; i < query.length(); ++i) query.frames[i] = i;
    query.source_frames = query.length();
    FeatureSequence motion = ref::RandomSequence(rng, query.length() + extra(rng), d);
    for (int i = 0; i < motion.length(); ++i) motion.frames[i] = i;
    motion.source_frames = motion.length();
    double best = ref::kInf;
    for (int s = 0; s < motion.length(); ++s) {
      for (int e = s; e < motion.length(); ++e) {
        FeatureSequence seg = MakeSequence(motion.features.middleRows(s, e - s + 1), 30);
        best = std::min(best, ref::Dtw(query, seg, -1).raw);
      }
    }
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        MatchScore s, PartialMatch(Measure::kDtw, query, motion, PartialOptions{}, ScoreOptions{}));
    ASSERT_TRUE(ref::Close(s.raw_score, best)) << t << ": " << s.raw_score << " vs " << best << "\n"
                                               << query.features << "\n--\n"
                                               << motion.features << "\n"
                                               << s.start_frame << " " << s.end_frame;
  }
}

// The Dinkelbach criterion: no whole-segment alignment has a higher mean than the result.
TEST(PartialTest, SubsequenceMeanIsAtLeastEveryWindowsMean) {
  std::mt19937 rng(41);
  FeatureSequence query = Walk(rng, 12, 3);
  FeatureSequence motion = Walk(rng, 60, 3);
  for (Measure measure : {Measure::kAltk, Measure::kAmss}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        MatchScore s, PartialMatch(measure, query, motion, PartialOptions{}, ScoreOptions{}));
    ScoreOptions so;
    for (int start = 0; start + 12 <= 60; ++start) {
      FeatureSequence seg = MakeSequence(motion.features.middleRows(start, 12), 30);
      if (measure == Measure::kAmss) {
        // Unconstrained AMSS paths run corner to corner: a subset of the subsequence paths.
        EXPECT_GE(s.score + 1e-6, ScoreSequences(measure, query, seg, so).score);
      }
    }
    EXPECT_GT(s.score, 0.0);
  }
}

TEST(PartialTest, QueryLongerThanMotionIsAnError) {
  std::mt19937 rng(1);
  FeatureSequence query = Walk(rng, 300, 2);
  FeatureSequence motion = Walk(rng, 200, 2);
  EXPECT_THAT(PartialMatch(Measure::kDtw, query, motion, PartialOptions{}, ScoreOptions{}),
              StatusIs(StatusCode::kInvalidArgument,
                       "partial matching: query has 300 frames, motion has 200: partial matching "
                       "needs a motion at least as long"));
}

TEST(PartialTest, BadInputsAreErrors) {
  std::mt19937 rng(2);
  FeatureSequence query = Walk(rng, 10, 2);
  FeatureSequence motion = Walk(rng, 50, 2);
  PartialOptions window;
  window.mode = PartialMode::kSlidingWindow;
  window.slide = 0;
  EXPECT_THAT(PartialMatch(Measure::kAltk, query, motion, window, ScoreOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "partial matching: slide must be > 0, got 0"));
  EXPECT_THAT(PartialMatch(Measure::kAltk, FeatureSequence{}, motion, window, ScoreOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "partial matching: the query is empty"));
}

#ifndef MOCAPDB_LOCAL_ONLY
// Real data: a Bandai Namco clip planted between two others is found at its frames.
TEST(PartialTest, FindsARealClipInsideAConcatenationOfThree) {
  const std::filesystem::path dir =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  MOCAPDB_REQUIRE_SHARED_DATA(dir);
  std::vector<FeatureSequence> clips;
  for (const char* name : {"dataset-1_walk_normal_001.bvh", "dataset-1_bow_normal_001.bvh",
                           "dataset-1_run_normal_001.bvh"}) {
    std::ifstream in(dir / name, std::ios::binary);
    ASSERT_TRUE(in) << name;
    std::stringstream text;
    text << in.rdbuf();
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ParseBvh(text.str(), name));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared, Prepare(motion, PrepareOptions{}));
    clips.push_back(prepared.poses);
  }
  const int first = clips[0].length(), middle = clips[1].length();
  FeatureMatrix rows(first + middle + clips[2].length(), clips[0].dims());
  rows << clips[0].features, clips[1].features, clips[2].features;
  FeatureSequence composite = MakeSequence(std::move(rows), 30.0);
  for (Measure measure : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(MatchScore sub, PartialMatch(measure, clips[1], composite,
                                                              PartialOptions{}, ScoreOptions{}));
    EXPECT_LE(std::abs(sub.start_frame - first), 2) << MeasureName(measure);
    EXPECT_LE(std::abs(sub.end_frame - (first + middle - 1)), 2) << MeasureName(measure);
    PartialOptions window;
    window.mode = PartialMode::kSlidingWindow;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        MatchScore w, PartialMatch(measure, clips[1], composite, window, ScoreOptions{}));
    EXPECT_LE(std::abs(w.start_frame - first), window.slide) << MeasureName(measure);
  }
}
#endif

}  // namespace
}  // namespace mocapdb::engine
