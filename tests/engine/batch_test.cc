// Tests for engine/batch.h: parallel results equal the serial loop bitwise, in order.
#include "engine/batch.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/engine/reference_scorers.h"

namespace mocapdb::engine {
namespace {

namespace ref = reference;

TEST(BatchTest, EqualsTheSerialLoopForEveryMeasureAndThreadCount) {
  std::mt19937 rng(16);
  std::uniform_int_distribution<int> len(2, 40);
  FeatureSequence q = ref::RandomSequence(rng, 30, 5);
  std::vector<FeatureSequence> cands;
  for (int i = 0; i < 64; ++i) cands.push_back(ref::RandomSequence(rng, len(rng), 5));
  std::vector<const FeatureSequence*> ptrs;
  for (const auto& c : cands) ptrs.push_back(&c);
  ptrs.push_back(nullptr);
  ScoreOptions options;
  options.want_path = true;
  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    for (int threads : {0, 1, 2, 3}) {
      std::vector<MatchScore> batch = ScoreBatch(m, q, ptrs, options, threads);
      ASSERT_EQ(batch.size(), ptrs.size());
      for (size_t i = 0; i < cands.size(); ++i) {
        const MatchScore serial = ScoreSequences(m, q, cands[i], options);
        EXPECT_EQ(batch[i].score, serial.score);
        EXPECT_EQ(batch[i].raw_score, serial.raw_score);
        EXPECT_EQ(batch[i].path, serial.path);
      }
      EXPECT_EQ(batch.back().path_cells, 0);
    }
  }
  EXPECT_TRUE(ScoreBatch(Measure::kDtw, q, {}, options, 2).empty());
}

}  // namespace
}  // namespace mocapdb::engine
