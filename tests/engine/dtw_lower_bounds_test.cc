// Tests for engine/dtw_lower_bounds.h: the bounds bound, abandoning agrees with DtwScore, and the
// k-NN cascade returns exactly the brute-force top k while pruning on clustered data.
#include "engine/dtw_lower_bounds.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tests/engine/reference_scorers.h"

namespace mocapdb::engine {
namespace {

namespace ref = reference;

FeatureSequence Walk(std::mt19937& rng, int n, int dims, float offset) {
  std::normal_distribution<float> step(0.0f, 1.0f);
  FeatureMatrix rows(n, dims);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < dims; ++d) rows(i, d) = (i > 0 ? rows(i - 1, d) : offset) + step(rng);
  return MakeSequence(std::move(rows), 30.0);
}

TEST(DtwLowerBoundsTest, HandComputedKim) {
  FeatureSequence a = ref::SequenceOf({{0, 0}, {5, 5}, {3, 4}});
  FeatureSequence b = ref::SequenceOf({{0, 1}, {0, 0}});
  EXPECT_DOUBLE_EQ(LbKim(a, b), 1.0 + 5.0);
  FeatureSequence one = ref::SequenceOf({{3, 4}});
  FeatureSequence origin = ref::SequenceOf({{0, 0}});
  EXPECT_DOUBLE_EQ(LbKim(one, origin), 5.0);  // a single cell is counted once
}

TEST(DtwLowerBoundsTest, HandComputedKeogh) {
  // Query 1-D rows 0, 2, 4 with band 0 and equal lengths: the envelope is the query itself.
  FeatureSequence q = ref::SequenceOf({{0}, {2}, {4}});
  FeatureSequence c = ref::SequenceOf({{1}, {2}, {7}});
  DtwEnvelope env = BuildEnvelope(q, 3, 0);
  EXPECT_DOUBLE_EQ(LbKeogh(env, c), 1.0 + 0.0 + 3.0);
  DtwEnvelope wide = BuildEnvelope(q, 3, 1);  // rows [0,2], [0,4], [2,4]
  EXPECT_DOUBLE_EQ(LbKeogh(wide, c), 0.0 + 0.0 + 3.0);
}

TEST(DtwLowerBoundsTest, BoundsNeverExceedTheRawDistance) {
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> len(1, 12), dims(1, 5), band(-1, 4);
  for (int t = 0; t < 500; ++t) {
    const int d = dims(rng);
    FeatureSequence q = ref::RandomSequence(rng, len(rng), d);
    FeatureSequence c = ref::RandomSequence(rng, len(rng), d);
    DtwOptions o;
    o.band = band(rng);
    const double raw = ref::Dtw(q, c, o.band).raw;
    ASSERT_LE(LbKim(q, c), raw * (1 + 1e-6) + 1e-6) << t;
    ASSERT_LE(LbKeogh(BuildEnvelope(q, c.length(), o.band), c), raw * (1 + 1e-6) + 1e-6) << t;
  }
}

TEST(DtwLowerBoundsTest, AbandoningAgreesWithDtw) {
  std::mt19937 rng(13);
  for (int t = 0; t < 100; ++t) {
    FeatureSequence a = Walk(rng, 30, 3, 0);
    FeatureSequence b = Walk(rng, 25, 3, 0);
    DtwOptions o;
    o.band = 6;
    const MatchScore full = DtwScore(a, b, o);
    bool abandoned = true;
    MatchScore loose = DtwScoreAbandoning(a, b, o, -full.score * 1.01, &abandoned);
    EXPECT_FALSE(abandoned);
    EXPECT_EQ(loose.score, full.score);
    // The row minimum is a weak bound: abandoning happens only well below the true mean.
    DtwScoreAbandoning(a, b, o, -full.score * 0.01, &abandoned);
    EXPECT_TRUE(abandoned);
  }
}

std::vector<std::pair<int, double>> BruteForce(const FeatureSequence& q,
                                               const std::vector<FeatureSequence>& cands, int k,
                                               const DtwOptions& o) {
  std::vector<std::pair<int, double>> all;
  for (int i = 0; i < static_cast<int>(cands.size()); ++i)
    all.emplace_back(i, DtwScore(q, cands[i], o).score);
  std::stable_sort(all.begin(), all.end(),
                   [](const auto& x, const auto& y) { return x.second > y.second; });
  all.resize(std::min<size_t>(all.size(), k));
  return all;
}

TEST(DtwLowerBoundsTest, KnnEqualsBruteForceAndPrunes) {
  std::mt19937 rng(14);
  std::uniform_int_distribution<int> len(30, 50);
  std::uniform_int_distribution<int> cluster(0, 4);
  std::vector<FeatureSequence> cands;
  for (int i = 0; i < 120; ++i) cands.push_back(Walk(rng, len(rng), 6, 25.0f * cluster(rng)));
  std::vector<const FeatureSequence*> ptrs;
  for (const auto& c : cands) ptrs.push_back(&c);
  KnnStats total;
  for (int band : {-1, 5}) {
    for (int k : {1, 5, 200}) {
      for (int qi = 0; qi < 4; ++qi) {
        FeatureSequence q = Walk(rng, 40, 6, 25.0f * qi);
        DtwOptions o;
        o.band = band;
        KnnStats stats;
        auto knn = DtwKnn(q, ptrs, k, o, &stats);
        auto brute = BruteForce(q, cands, k, o);
        ASSERT_EQ(knn.size(), brute.size());
        for (size_t r = 0; r < knn.size(); ++r) {
          EXPECT_EQ(knn[r].first, brute[r].first) << band << " " << k << " " << r;
          EXPECT_EQ(knn[r].second.score, brute[r].second);
        }
        EXPECT_EQ(stats.candidates, 120);
        EXPECT_EQ(stats.pruned_by_kim + stats.pruned_by_keogh + stats.abandoned + stats.full, 120);
        total.pruned_by_kim += stats.pruned_by_kim;
        total.pruned_by_keogh += stats.pruned_by_keogh;
        total.abandoned += stats.abandoned;
      }
    }
  }
  EXPECT_GT(total.pruned_by_kim + total.pruned_by_keogh + total.abandoned, 0);
  std::printf("pruned: kim %d keogh %d abandoned %d\n", total.pruned_by_kim, total.pruned_by_keogh,
              total.abandoned);
}

TEST(DtwLowerBoundsTest, KnnEdgeCases) {
  std::mt19937 rng(15);
  FeatureSequence q = Walk(rng, 10, 2, 0);
  FeatureSequence c = Walk(rng, 10, 2, 0);
  std::vector<const FeatureSequence*> ptrs = {&c, nullptr};
  EXPECT_TRUE(DtwKnn(q, ptrs, 0, DtwOptions{}, nullptr).empty());
  auto one = DtwKnn(q, ptrs, 3, DtwOptions{}, nullptr);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].first, 0);
}

}  // namespace
}  // namespace mocapdb::engine
