// Tests of engine/coarse_index.h: exact neighbours and (not squared) distances on hand-made
// points, equality with brute force in exact mode, Add / Remove / rebuild after growth,
// Serialize -> Deserialize, corrupt bytes, the fingerprint, KnnFiltered, and the index over
// real Bandai Namco summaries when the prepared pipeline and the data are present.
#include "engine/coarse_index.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <random>
#include <set>
#include <thread>

#include "engine/pca.h"
#include "engine/prepare.h"
#include "engine/summary.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using Neighbours = std::vector<std::pair<int64_t, float>>;

CoarseIndexOptions Exact() {
  CoarseIndexOptions o;
  o.checks = kExactChecks;
  return o;
}

Eigen::MatrixXf RandomPoints(int n, int d, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  Eigen::MatrixXf m(n, d);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(rng);
  return m;
}

std::vector<int64_t> Ids(int n, int64_t first = 100) {
  std::vector<int64_t> ids(n);
  std::iota(ids.begin(), ids.end(), first);
  return ids;
}

// Exact answer in double, ties by id.
Neighbours BruteForce(const std::vector<int64_t>& ids, const Eigen::MatrixXf& points,
                      const Eigen::VectorXf& q, int k) {
  std::vector<std::pair<double, int64_t>> all;
  for (int i = 0; i < points.rows(); ++i) {
    all.emplace_back((points.row(i).transpose().cast<double>() - q.cast<double>()).norm(), ids[i]);
  }
  std::sort(all.begin(), all.end());
  Neighbours out;
  for (int i = 0; i < std::min<int>(k, all.size()); ++i) {
    out.emplace_back(all[i].second, static_cast<float>(all[i].first));
  }
  return out;
}

std::vector<int64_t> IdsOf(const Neighbours& r) {
  std::vector<int64_t> out;
  for (const auto& [id, d] : r) out.push_back(id);
  return out;
}

// Four points on a line plus one off it; distances are exact in float.
struct Small {
  std::vector<int64_t> ids{10, 20, 30, 40, 50};
  Eigen::MatrixXf points{{0, 0}, {3, 4}, {6, 8}, {-1, 0}, {0, 2}};
};

TEST(CoarseIndexTest, KnnGivesExactNeighboursAndEuclideanDistances) {
  Small s;
  for (const CoarseIndexOptions& options : {Exact(), CoarseIndexOptions{}}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(s.ids, s.points, options));
    EXPECT_EQ(index.size(), 5);
    EXPECT_EQ(index.dims(), 2);
    // From (0, 0): itself 0, (-1, 0) 1, (0, 2) 2, (3, 4) 5 (not 25: distances are not squared).
    EXPECT_THAT(index.Knn(Eigen::Vector2f(0, 0), 4),
                ::testing::ElementsAre(::testing::Pair(10, 0.0f), ::testing::Pair(40, 1.0f),
                                       ::testing::Pair(50, 2.0f), ::testing::Pair(20, 5.0f)));
    // From (6, 8): itself, then (3, 4) at 5.
    EXPECT_THAT(index.Knn(Eigen::Vector2f(6, 8), 2),
                ::testing::ElementsAre(::testing::Pair(30, 0.0f), ::testing::Pair(20, 5.0f)));
    // k larger than the index gives everything; k <= 0 nothing.
    EXPECT_EQ(index.Knn(Eigen::Vector2f(0, 0), 50).size(), 5u);
    EXPECT_TRUE(index.Knn(Eigen::Vector2f(0, 0), 0).empty());
    EXPECT_TRUE(index.Knn(Eigen::Vector2f(NAN, 0), 3).empty());
  }
}

TEST(CoarseIndexTest, TiesAreOrderedById) {
  // (1, 0) and (-1, 0) and (0, 1) are all at distance 1 from the origin.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      CoarseIndex index,
      CoarseIndex::Build({7, 3, 5}, Eigen::MatrixXf{{1, 0}, {-1, 0}, {0, 1}}, Exact()));
  EXPECT_THAT(IdsOf(index.Knn(Eigen::Vector2f(0, 0), 3)), ::testing::ElementsAre(3, 5, 7));
}

TEST(CoarseIndexTest, ExactModeEqualsBruteForceOnRandomPoints) {
  const Eigen::MatrixXf points = RandomPoints(2000, 16, 1);
  const std::vector<int64_t> ids = Ids(2000);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(ids, points, Exact()));
  const Eigen::MatrixXf queries = RandomPoints(50, 16, 2);
  for (int q = 0; q < queries.rows(); ++q) {
    const Eigen::VectorXf query = queries.row(q).transpose();
    const Neighbours got = index.Knn(query, 20);
    const Neighbours want = BruteForce(ids, points, query, 20);
    ASSERT_EQ(IdsOf(got), IdsOf(want)) << "query " << q;
    for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i].second, want[i].second, 1e-4f);
  }
}

TEST(CoarseIndexTest, ApproximateModeHasHighRecallOnRandomPoints) {
  // A property, not a speed claim: the default options find most true neighbours.
  const Eigen::MatrixXf points = RandomPoints(2000, 16, 3);
  const std::vector<int64_t> ids = Ids(2000);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(ids, points, {}));
  const Eigen::MatrixXf queries = RandomPoints(50, 16, 4);
  int hits = 0;
  for (int q = 0; q < queries.rows(); ++q) {
    const Eigen::VectorXf query = queries.row(q).transpose();
    const std::vector<int64_t> got = IdsOf(index.Knn(query, 10));
    const std::vector<int64_t> want = IdsOf(BruteForce(ids, points, query, 10));
    for (int64_t id : got) hits += std::count(want.begin(), want.end(), id);
  }
  EXPECT_GT(hits, 300);  // of 500
}

TEST(CoarseIndexTest, EmptyIndexIsValid) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index,
                               CoarseIndex::Build({}, Eigen::MatrixXf(0, 0), {}));
  EXPECT_EQ(index.size(), 0);
  EXPECT_EQ(index.dims(), 0);
  EXPECT_TRUE(index.Knn(Eigen::Vector3f(1, 2, 3), 5).empty());
  EXPECT_TRUE(index.KnnFiltered(Eigen::Vector3f(1, 2, 3), 5, [](int64_t) { return true; }).empty());
  // The first Add sets the dimension.
  ASSERT_THAT(index.Add(1, Eigen::Vector3f(1, 2, 3)), IsOk());
  EXPECT_EQ(index.dims(), 3);
  EXPECT_THAT(index.Knn(Eigen::Vector3f(1, 2, 2), 5),
              ::testing::ElementsAre(::testing::Pair(1, 1.0f)));
  EXPECT_THAT(
      index.Add(2, Eigen::Vector2f(1, 2)),
      StatusIs(StatusCode::kInvalidArgument, "coarse index: vector of 2 values for an index of 3"));
}

TEST(CoarseIndexTest, BuildRejectsBadInput) {
  EXPECT_THAT(CoarseIndex::Build({1, 2}, Eigen::MatrixXf::Zero(3, 2), {}),
              StatusIs(StatusCode::kInvalidArgument, "coarse index: 2 ids for 3 points"));
  EXPECT_THAT(CoarseIndex::Build({1, 2, 1}, Eigen::MatrixXf::Zero(3, 2), {}),
              StatusIs(StatusCode::kInvalidArgument, "coarse index: duplicate id 1"));
  Eigen::MatrixXf bad = Eigen::MatrixXf::Zero(3, 2);
  bad(2, 1) = INFINITY;
  EXPECT_THAT(CoarseIndex::Build({1, 2, 3}, bad, {}),
              StatusIs(StatusCode::kInvalidArgument,
                       "coarse index: non-finite value in the vector of id 3"));
  EXPECT_THAT(CoarseIndex::Build({1}, Eigen::MatrixXf(1, 0), {}),
              StatusIs(StatusCode::kInvalidArgument, "coarse index: vectors of 0 values"));
  CoarseIndexOptions options;
  options.trees = 0;
  EXPECT_THAT(CoarseIndex::Build({1}, Eigen::MatrixXf::Zero(1, 2), options),
              StatusIs(StatusCode::kInvalidArgument,
                       "coarse index options: trees must be in 1..64, got 0"));
  options = {};
  options.checks = 0;
  EXPECT_THAT(ValidateCoarseIndexOptions(options),
              StatusIs(StatusCode::kInvalidArgument, "checks must be >= 1 or -1 (exact), got 0"));
  options = {};
  options.rebuild_factor = 1;
  EXPECT_THAT(ValidateCoarseIndexOptions(options),
              StatusIs(StatusCode::kInvalidArgument, "rebuild_factor must be in (1, 1000]"));
}

TEST(CoarseIndexTest, AddThenKnnFindsTheNewPoint) {
  Small s;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(s.ids, s.points, {}));
  ASSERT_THAT(index.Add(60, Eigen::Vector2f(10, 10)), IsOk());
  EXPECT_EQ(index.size(), 6);
  EXPECT_TRUE(index.Contains(60));
  EXPECT_THAT(index.Knn(Eigen::Vector2f(10, 11), 1),
              ::testing::ElementsAre(::testing::Pair(60, 1.0f)));
  EXPECT_THAT(index.Add(60, Eigen::Vector2f(0, 0)),
              StatusIs(StatusCode::kInvalidArgument, "coarse index: id 60 already present"));
  EXPECT_THAT(index.Add(70, Eigen::Vector3f(0, 0, 0)),
              StatusIs(StatusCode::kInvalidArgument, "vector of 3 values for an index of 2"));
  EXPECT_THAT(index.Add(70, Eigen::Vector2f(NAN, 0)),
              StatusIs(StatusCode::kInvalidArgument, "non-finite value in the vector of id 70"));
  EXPECT_EQ(index.size(), 6);
}

TEST(CoarseIndexTest, RemoveHidesThePoint) {
  Small s;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(s.ids, s.points, Exact()));
  ASSERT_THAT(index.Remove(40), IsOk());
  EXPECT_EQ(index.size(), 4);
  EXPECT_FALSE(index.Contains(40));
  EXPECT_THAT(IdsOf(index.Knn(Eigen::Vector2f(-1, 0), 5)), ::testing::ElementsAre(10, 50, 20, 30));
  EXPECT_THAT(index.Remove(40), StatusIs(StatusCode::kNotFound, "coarse index: id 40 not present"));
  // The id may come back with another point.
  ASSERT_THAT(index.Add(40, Eigen::Vector2f(6, 9)), IsOk());
  EXPECT_THAT(index.Knn(Eigen::Vector2f(6, 9), 1),
              ::testing::ElementsAre(::testing::Pair(40, 0.0f)));
  // Removing everything leaves a valid empty index of the same dimension.
  for (int64_t id : {10, 20, 30, 40, 50}) ASSERT_THAT(index.Remove(id), IsOk());
  EXPECT_EQ(index.size(), 0);
  EXPECT_EQ(index.dims(), 2);
  EXPECT_TRUE(index.Knn(Eigen::Vector2f(0, 0), 3).empty());
  ASSERT_THAT(index.Add(1, Eigen::Vector2f(0, 0)), IsOk());
  EXPECT_THAT(index.Knn(Eigen::Vector2f(0, 1), 3),
              ::testing::ElementsAre(::testing::Pair(1, 1.0f)));
}

TEST(CoarseIndexTest, GrowthAndRemovalsWithRebuildsKeepResultsExact) {
  // Start from 100 points and grow to 1,000 (several rebuilds at factor 2), removing every third
  // point (compactions), checking against brute force along the way.
  const Eigen::MatrixXf all = RandomPoints(1000, 8, 5);
  const std::vector<int64_t> all_ids = Ids(1000, 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      CoarseIndex index,
      CoarseIndex::Build(std::vector<int64_t>(all_ids.begin(), all_ids.begin() + 100),
                         all.topRows(100), Exact()));
  std::set<int64_t> live(all_ids.begin(), all_ids.begin() + 100);
  const Eigen::MatrixXf queries = RandomPoints(5, 8, 6);
  for (int i = 100; i < 1000; ++i) {
    ASSERT_THAT(index.Add(all_ids[i], all.row(i).transpose()), IsOk());
    live.insert(all_ids[i]);
    if (i % 3 == 0) {
      ASSERT_THAT(index.Remove(all_ids[i - 50]), IsOk());
      live.erase(all_ids[i - 50]);
    }
    if (i % 150 == 0 || i == 999) {
      std::vector<int64_t> ids(live.begin(), live.end());
      Eigen::MatrixXf points(ids.size(), 8);
      for (size_t r = 0; r < ids.size(); ++r) points.row(r) = all.row(ids[r]);
      ASSERT_EQ(index.size(), static_cast<int>(ids.size()));
      for (int q = 0; q < queries.rows(); ++q) {
        const Eigen::VectorXf query = queries.row(q).transpose();
        ASSERT_EQ(IdsOf(index.Knn(query, 10)), IdsOf(BruteForce(ids, points, query, 10)))
            << "after adding " << i;
      }
      EXPECT_EQ(index.Fingerprint(), CoarseIndex::FingerprintOf(ids, points));
    }
  }
}

TEST(CoarseIndexTest, SerializeDeserializeGivesIdenticalResults) {
  const Eigen::MatrixXf points = RandomPoints(3000, 24, 7);
  for (bool trees : {true, false}) {
    CoarseIndexOptions options;  // approximate: identical answers need the stored trees
    options.serialize_trees = trees;
    if (!trees) options.checks = kExactChecks;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(Ids(3000), points, options));
    // With added and removed points, so the FLANN state is not a fresh build.
    const Eigen::MatrixXf more = RandomPoints(200, 24, 8);
    for (int i = 0; i < 200; ++i)
      ASSERT_THAT(index.Add(10000 + i, more.row(i).transpose()), IsOk());
    for (int64_t id = 100; id < 400; id += 2) ASSERT_THAT(index.Remove(id), IsOk());
    const std::string bytes = index.Serialize();
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex back, CoarseIndex::Deserialize(bytes, options));
    EXPECT_EQ(back.size(), index.size());
    EXPECT_EQ(back.dims(), 24);
    EXPECT_EQ(back.Fingerprint(), index.Fingerprint());
    EXPECT_EQ(back.Serialize(), bytes) << "serialise is stable across a round trip";
    const Eigen::MatrixXf queries = RandomPoints(40, 24, 9);
    for (int q = 0; q < queries.rows(); ++q) {
      const Eigen::VectorXf query = queries.row(q).transpose();
      ASSERT_EQ(back.Knn(query, 50), index.Knn(query, 50)) << "query " << q << " trees " << trees;
    }
    // The loaded index stays usable.
    ASSERT_THAT(back.Add(99999, Eigen::VectorXf::Zero(24)), IsOk());
    EXPECT_THAT(back.Knn(Eigen::VectorXf::Zero(24), 1),
                ::testing::ElementsAre(::testing::Pair(99999, 0.0f)));
  }
}

TEST(CoarseIndexTest, DeserializeWithOtherTreeCountRebuilds) {
  Small s;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(s.ids, s.points, Exact()));
  CoarseIndexOptions other = Exact();
  other.trees = 2;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex back,
                               CoarseIndex::Deserialize(index.Serialize(), other));
  EXPECT_EQ(back.Knn(Eigen::Vector2f(0, 0), 5), index.Knn(Eigen::Vector2f(0, 0), 5));
}

TEST(CoarseIndexTest, EmptyIndexRoundTrips) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index,
                               CoarseIndex::Build({}, Eigen::MatrixXf(0, 5), {}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex back, CoarseIndex::Deserialize(index.Serialize(), {}));
  EXPECT_EQ(back.size(), 0);
  EXPECT_EQ(back.dims(), 5);
  EXPECT_EQ(back.Fingerprint(), index.Fingerprint());
}

TEST(CoarseIndexTest, DeserializeRejectsCorruptBytesWithoutCrashing) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index,
                               CoarseIndex::Build(Ids(40), RandomPoints(40, 3, 10), {}));
  ASSERT_THAT(index.Remove(105), IsOk());
  const std::string good = index.Serialize();
  EXPECT_THAT(CoarseIndex::Deserialize("", {}),
              StatusIs(StatusCode::kCorruption, "coarse index: truncated: 0 bytes"));
  EXPECT_THAT(CoarseIndex::Deserialize(std::string(good.size(), '\x7f'), {}),
              StatusIs(StatusCode::kCorruption, "coarse index: bad magic"));
  std::string version = good;
  version[8] = 9;
  EXPECT_THAT(CoarseIndex::Deserialize(version, {}),
              StatusIs(StatusCode::kCorruption, "coarse index: unsupported version 9"));
  EXPECT_THAT(CoarseIndex::Deserialize(good.substr(0, good.size() - 3), {}),
              StatusIs(StatusCode::kCorruption, "coarse index: length"));
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x01;
  EXPECT_THAT(CoarseIndex::Deserialize(flipped, {}),
              StatusIs(StatusCode::kCorruption, "coarse index: checksum mismatch"));
  std::string huge = good;
  huge[24 + 7] = 0x40;  // slots ~ 2^62
  EXPECT_THAT(CoarseIndex::Deserialize(huge, {}),
              StatusIs(StatusCode::kCorruption, "too short for the header's counts"));
  // Every truncation and every flipped byte ends in Corruption.
  for (size_t len = 0; len < good.size(); ++len) {
    ASSERT_EQ(CoarseIndex::Deserialize(good.substr(0, len), {}).status().code(),
              StatusCode::kCorruption)
        << len;
  }
  for (size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] ^= 0xa5;
    ASSERT_EQ(CoarseIndex::Deserialize(bad, {}).status().code(), StatusCode::kCorruption) << i;
  }
  // Random garbage of many lengths.
  std::mt19937 rng(12);
  for (int round = 0; round < 200; ++round) {
    std::string junk(rng() % 400, '\0');
    for (char& c : junk) c = static_cast<char>(rng());
    if (round % 2 == 0) {  // a valid header prefix followed by garbage
      std::copy_n(good.begin(), std::min<size_t>(48, junk.size()), junk.begin());
    }
    EXPECT_EQ(CoarseIndex::Deserialize(junk, {}).status().code(), StatusCode::kCorruption);
  }
}

TEST(CoarseIndexTest, FingerprintTracksContentNotOrder) {
  Small s;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(s.ids, s.points, {}));
  const uint64_t base = index.Fingerprint();
  EXPECT_EQ(base, CoarseIndex::FingerprintOf(s.ids, s.points));
  // Reordering the pairs does not change it.
  const std::vector<int64_t> reordered_ids{50, 30, 10, 40, 20};
  const Eigen::MatrixXf reordered{{0, 2}, {6, 8}, {0, 0}, {-1, 0}, {3, 4}};
  EXPECT_EQ(CoarseIndex::FingerprintOf(reordered_ids, reordered), base);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex other, CoarseIndex::Build(reordered_ids, reordered, {}));
  EXPECT_EQ(other.Fingerprint(), base);
  // Any change of one value, or of which id holds which point, changes it.
  Eigen::MatrixXf changed = s.points;
  changed(2, 1) = std::nextafter(8.0f, 9.0f);
  EXPECT_NE(CoarseIndex::FingerprintOf(s.ids, changed), base);
  EXPECT_NE(CoarseIndex::FingerprintOf({20, 10, 30, 40, 50}, s.points), base);
  // Add and Remove change it; undoing them restores it.
  ASSERT_THAT(index.Add(60, Eigen::Vector2f(1, 1)), IsOk());
  const uint64_t added = index.Fingerprint();
  EXPECT_NE(added, base);
  ASSERT_THAT(index.Remove(60), IsOk());
  EXPECT_EQ(index.Fingerprint(), base);
  ASSERT_THAT(index.Remove(10), IsOk());
  EXPECT_NE(index.Fingerprint(), base);
  EXPECT_NE(index.Fingerprint(), added);
}

TEST(CoarseIndexTest, KnnFilteredHonoursTheFilter) {
  const Eigen::MatrixXf points = RandomPoints(5000, 8, 13);
  const std::vector<int64_t> ids = Ids(5000, 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(ids, points, Exact()));
  const Eigen::VectorXf query = RandomPoints(1, 8, 14).row(0).transpose();
  for (int64_t modulus : {2, 7, 97, 1000}) {
    auto keep = [modulus](int64_t id) { return id % modulus == 0; };
    const Neighbours got = index.KnnFiltered(query, 20, keep);
    std::vector<int64_t> kept_ids;
    for (int64_t id : ids) {
      if (keep(id)) kept_ids.push_back(id);
    }
    Eigen::MatrixXf kept(kept_ids.size(), 8);
    for (size_t r = 0; r < kept_ids.size(); ++r) kept.row(r) = points.row(kept_ids[r]);
    const Neighbours want = BruteForce(kept_ids, kept, query, 20);
    EXPECT_EQ(got.size(), std::min<size_t>(20, kept_ids.size())) << modulus;
    EXPECT_EQ(IdsOf(got), IdsOf(want)) << modulus;
    for (const auto& [id, d] : got) EXPECT_TRUE(keep(id));
  }
  EXPECT_TRUE(index.KnnFiltered(query, 5, [](int64_t) { return false; }).empty());
}

TEST(CoarseIndexTest, ConcurrentKnnAgreesWithSerialKnn) {
  const Eigen::MatrixXf points = RandomPoints(4000, 16, 15);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(Ids(4000), points, {}));
  const Eigen::MatrixXf queries = RandomPoints(64, 16, 16);
  std::vector<Neighbours> serial(queries.rows()), parallel(queries.rows());
  for (int q = 0; q < queries.rows(); ++q) serial[q] = index.Knn(queries.row(q).transpose(), 10);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int q = t; q < queries.rows(); q += 4) {
        parallel[q] = index.Knn(queries.row(q).transpose(), 10);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(parallel, serial);
}

TEST(CoarseIndexTest, RealBandaiSummariesFindThemselvesAndSurviveARoundTrip) {
  const std::filesystem::path dir =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  MOCAPDB_REQUIRE_SHARED_DATA(dir);
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 174u);
  const SummaryOptions summary;  // PAA, 8 segments
  Eigen::MatrixXf summaries;
  std::vector<int64_t> ids;
  for (size_t i = 0; i < files.size(); ++i) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ReadMotionFile(files[i]));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared, Prepare(motion, PrepareOptions{}));
    const Eigen::VectorXf v = SummaryVector(prepared.poses, summary);
    ASSERT_EQ(v.size(), SummaryLength(summary, prepared.poses.dims()));
    if (summaries.size() == 0) summaries.resize(static_cast<Eigen::Index>(files.size()), v.size());
    summaries.row(static_cast<Eigen::Index>(i)) = v.transpose();
    ids.push_back(static_cast<int64_t>(i));
  }
  // Reduced by PCA to 32 dimensions, as the search layer may do.
  const PcaModel pca = FitPca(summaries, 32);
  Eigen::MatrixXf reduced(summaries.rows(), 32);
  for (Eigen::Index i = 0; i < summaries.rows(); ++i) {
    reduced.row(i) = Project(pca, summaries.row(i).transpose()).transpose();
  }
  for (const Eigen::MatrixXf* points : {&summaries, &reduced}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex index, CoarseIndex::Build(ids, *points, {}));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CoarseIndex back, CoarseIndex::Deserialize(index.Serialize(), {}));
    for (Eigen::Index i = 0; i < points->rows(); ++i) {
      const Eigen::VectorXf q = points->row(i).transpose();
      const Neighbours got = index.Knn(q, 5);
      ASSERT_FALSE(got.empty());
      EXPECT_EQ(got[0].first, i) << files[i].filename();
      EXPECT_EQ(got[0].second, 0.0f);
      ASSERT_EQ(back.Knn(q, 5), got) << files[i].filename();
    }
  }
}

}  // namespace
}  // namespace mocapdb::engine
