// Tests for search/rerank.h's pruning: with bounds (the default) the top k, its order, its scores
// and path lengths are exactly those of scoring every candidate (Pruning::kNone), for the three
// measures, several k, one and two threads, with and without paths; on generated clustered
// sequences (where the bounds prune most candidates) and on the Bandai Namco clips prepared as
// the product prepares them.
#include "search/rerank.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "importers/motion_files.h"
#include "search/configuration.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::search {
namespace {

namespace fs = std::filesystem;
using Sequences = std::vector<std::shared_ptr<const engine::Prepared>>;

// Rows near one of a few cluster directions, with a random walk on top; the same rows serve as
// poses (DTW, AMSS) and features (A-LTK).
engine::FeatureSequence Clustered(std::mt19937& rng, int n, const Eigen::RowVectorXf& centre) {
  std::normal_distribution<float> step(0.0f, 0.3f);
  engine::FeatureMatrix rows(n, centre.size());
  Eigen::RowVectorXf walk = Eigen::RowVectorXf::Zero(centre.size());
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < centre.size(); ++d) walk(d) += step(rng);
    rows.row(i) = centre + walk;
  }
  return engine::MakeSequence(std::move(rows), 30.0);
}

Sequences GeneratedSequences(std::mt19937& rng, int count, int dims) {
  std::normal_distribution<float> value(0.0f, 3.0f);
  std::uniform_int_distribution<int> len(5, 40);
  std::vector<Eigen::RowVectorXf> centres(6, Eigen::RowVectorXf(dims));
  for (auto& c : centres) {
    for (int d = 0; d < dims; ++d) c(d) = value(rng);
  }
  Sequences out;
  for (int i = 0; i < count; ++i) {
    auto p = std::make_shared<engine::Prepared>();
    p->poses = Clustered(rng, len(rng), centres[i % centres.size()]);
    p->features = p->poses;
    out.push_back(std::move(p));
  }
  return out;
}

struct Counts {
  int pruned = 0, abandoned = 0, ranked = 0;
};

// Compares the pruned rerank with the full one for every option; adds up what was pruned.
void ExpectSameTopK(const engine::Prepared& query, const std::vector<int64_t>& ids,
                    const Sequences& sequences, Counts* counts) {
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    for (int k : {1, 3, 10}) {
      for (int threads : {1, 2}) {
        for (bool want_path : {false, true}) {
          if (want_path && (threads == 2 || k == 3)) continue;  // paths: a few cases suffice
          QueryOptions options;
          options.measure = measure;
          options.k = k;
          options.threads = threads;
          options.want_path = want_path;
          const std::string where =
              std::string(engine::MeasureName(measure)) + " k=" + std::to_string(k) +
              " threads=" + std::to_string(threads) + (want_path ? " path" : "");
          Result<Reranked> full = RerankTopK(query, ids, sequences, options, Pruning::kNone);
          Result<Reranked> pruned = RerankTopK(query, ids, sequences, options, Pruning::kBounds);
          ASSERT_TRUE(full.ok() && pruned.ok()) << where;
          EXPECT_EQ(full->pruned + full->abandoned, 0) << where;
          EXPECT_EQ(pruned->scored, full->scored) << where;
          ASSERT_EQ(pruned->top.size(), full->top.size()) << where;
          for (size_t r = 0; r < full->top.size(); ++r) {
            const auto& [id, score] = full->top[r];
            EXPECT_EQ(pruned->top[r].first, id) << where << " rank " << r;
            // Bitwise: the same scorer on the same pair.
            EXPECT_EQ(pruned->top[r].second.score, score.score) << where << " rank " << r;
            EXPECT_EQ(pruned->top[r].second.raw_score, score.raw_score) << where;
            EXPECT_EQ(pruned->top[r].second.path_cells, score.path_cells) << where;
            EXPECT_EQ(pruned->top[r].second.path, score.path) << where;
          }
          counts->pruned += pruned->pruned;
          counts->abandoned += pruned->abandoned;
          counts->ranked += pruned->scored;
        }
      }
    }
  }
}

TEST(RerankPruningTest, SameTopKOnGeneratedClusters) {
  std::mt19937 rng(2323);
  const Sequences all = GeneratedSequences(rng, 121, 4);
  Counts counts;
  for (int q = 0; q < 3; ++q) {
    std::vector<int64_t> ids;
    Sequences candidates;
    for (int i = 0; i < static_cast<int>(all.size()); ++i) {
      if (i == q) continue;
      ids.push_back(1000 + (i * 7919) % 500);  // ids not in candidate order
      candidates.push_back(all[i]);
    }
    // Near copies of the query, so that the top k scores lie close to the best possible and a
    // bound even a few per cent too tight would drop one of them.
    for (int c = 0; c < 16; ++c) {
      std::normal_distribution<float> jitter(0.0f, 0.01f * (c + 1));
      auto copy = std::make_shared<engine::Prepared>(*all[q]);
      for (int r = 0; r < copy->poses.length(); ++r) {
        for (int d = 0; d < copy->poses.dims(); ++d) copy->poses.features(r, d) += jitter(rng);
      }
      copy->poses = engine::MakeSequence(copy->poses.features, 30.0);
      copy->features = copy->poses;
      ids.push_back(2000 + c);
      candidates.push_back(std::move(copy));
    }
    ExpectSameTopK(*all[q], ids, candidates, &counts);
  }
  // The bounds must actually prune here (six well separated clusters).
  EXPECT_GT(counts.pruned + counts.abandoned, counts.ranked / 3);
}

TEST(RerankPruningTest, SameTopKWhenTheDtwBoundsAreNearlyTight) {
  // A 40-row query, three base rows stretched, against 3-row copies of the base rows: DTW
  // pairs each query row with one candidate row, so a path has about 40 cells, close to the
  // n + m - 1 = 42 that early abandoning divides by; a threshold even somewhat too tight would
  // abandon one of the top k.
  std::mt19937 rng(99);
  engine::FeatureMatrix base(3, 4);
  base << 0, 0, 0, 0, 5, 1, 0, 2, 9, 3, 1, 4;
  engine::FeatureMatrix stretched(40, 4);
  for (int r = 0; r < 40; ++r) stretched.row(r) = base.row(r * 3 / 40);
  engine::Prepared query;
  query.poses = engine::MakeSequence(std::move(stretched), 30.0);
  query.features = query.poses;
  Sequences candidates;
  std::vector<int64_t> ids;
  for (int c = 0; c < 240; ++c) {
    std::normal_distribution<float> jitter(0.0f, 0.05f * (1 + c % 12));
    // Noise on the middle row only: LB_Kim (first and last rows) is 0 for all, so the bounds
    // do not order the candidates and the top k is spread over the whole scan.
    engine::FeatureMatrix rows = base;
    for (int d = 0; d < 4; ++d) rows(1, d) += jitter(rng);
    auto p = std::make_shared<engine::Prepared>();
    p->poses = engine::MakeSequence(std::move(rows), 30.0);
    p->features = p->poses;
    candidates.push_back(std::move(p));
    ids.push_back(c);
  }
  Counts counts;
  ExpectSameTopK(query, ids, candidates, &counts);
  EXPECT_GT(counts.abandoned, 0);
}

TEST(RerankPruningTest, EmptyAndTinyCandidates) {
  std::mt19937 rng(7);
  Sequences candidates = GeneratedSequences(rng, 30, 3);
  candidates[4] = std::make_shared<engine::Prepared>();  // empty: DTW -inf, A-LTK and AMSS 0
  auto one = std::make_shared<engine::Prepared>();
  one->poses = engine::MakeSequence(engine::FeatureMatrix::Ones(1, 3), 30.0);
  one->features = one->poses;
  candidates[9] = one;  // one row: no AMSS differences
  std::vector<int64_t> ids;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i) ids.push_back(i);
  Counts counts;
  ExpectSameTopK(*GeneratedSequences(rng, 1, 3)[0], ids, candidates, &counts);
}

TEST(RerankPruningTest, SameTopKOnTheBandaiClips) {
  MOCAPDB_REQUIRE_SHARED_DATA(mocapdb::testing::kBandai);
  // The 48 shortest clips (cost: the full reranks score every pair), as stored by default.
  std::vector<std::pair<int, fs::path>> files;
  std::vector<Motion> motions;
  for (const auto& entry : fs::directory_iterator(mocapdb::testing::kBandai)) {
    if (entry.path().extension() != ".bvh") continue;
    Result<Motion> m = ReadMotionFile(entry.path());
    ASSERT_TRUE(m.ok()) << entry.path();
    motions.push_back(std::move(m).value());
  }
  std::sort(motions.begin(), motions.end(), [](const Motion& a, const Motion& b) {
    return a.frame_count != b.frame_count ? a.frame_count < b.frame_count : a.name < b.name;
  });
  motions.resize(48);
  Sequences prepared;
  for (const Motion& m : motions) {
    Result<PreparedForStorage> p = PrepareForStorage(m, DefaultSearchConfig(), 1);
    ASSERT_TRUE(p.ok()) << m.name;
    prepared.push_back(std::make_shared<engine::Prepared>(std::move(p->prepared)));
  }
  Counts counts;
  for (int q : {0, 17, 40}) {
    std::vector<int64_t> ids;
    Sequences candidates;
    for (int i = 0; i < static_cast<int>(prepared.size()); ++i) {
      if (i == q) continue;
      ids.push_back(i);
      candidates.push_back(prepared[i]);
    }
    ExpectSameTopK(*prepared[q], ids, candidates, &counts);
  }
  RecordProperty("pruned", counts.pruned);
  RecordProperty("abandoned", counts.abandoned);
  RecordProperty("ranked", counts.ranked);
}

}  // namespace
}  // namespace mocapdb::search
