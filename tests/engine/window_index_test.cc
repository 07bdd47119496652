// Tests of engine/window_index.h: window counts and starts by hand, a piece cut at a window start
// found at distance 0, pieces cut anywhere with noise found among random-walk motions, the filter
// and the length rule, Build == Create + Add, Remove and the fingerprint, Serialize ->
// Deserialize answering the same, corrupt and truncated bytes, and the errors.
#include "engine/window_index.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

// A smooth random walk of `rows` rows of `dims` values (motion-like: neighbouring rows close).
FeatureSequence RandomWalk(int rows, int dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  FeatureMatrix m(rows, dims);
  Eigen::RowVectorXf velocity = Eigen::RowVectorXf::Zero(dims);
  Eigen::RowVectorXf at = Eigen::RowVectorXf::Zero(dims);
  for (int r = 0; r < rows; ++r) {
    for (int d = 0; d < dims; ++d) velocity(d) = 0.9f * velocity(d) + 0.1f * normal(rng);
    at += velocity;
    m.row(r) = at;
  }
  return MakeSequence(std::move(m), 30);
}

FeatureSequence Rows(const FeatureSequence& s, int first, int count, float noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0, noise);
  FeatureMatrix m = s.features.middleRows(first, count);
  if (noise > 0) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] += normal(rng);
  }
  return MakeSequence(std::move(m), 30);
}

Eigen::MatrixXf Sample(const std::vector<FeatureSequence>& motions) {
  Eigen::Index n = 0;
  for (const auto& m : motions) n += m.length();
  Eigen::MatrixXf out(n, motions[0].dims());
  n = 0;
  for (const auto& m : motions) {
    out.middleRows(n, m.length()) = m.features;
    n += m.length();
  }
  return out;
}

WindowIndexOptions ExactOptions() {
  WindowIndexOptions o;
  o.index.checks = kExactChecks;
  return o;
}

const auto kAll = [](int64_t) { return true; };

class WindowIndexTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 40; ++i) motions_.push_back(RandomWalk(150 + 10 * i, 9, 100 + i));
  }
  Result<WindowIndex> BuildAll(const WindowIndexOptions& options) {
    return WindowIndex::Build(Sample(motions_), options, [&](const WindowIndex::MotionSink& sink) {
      for (size_t i = 0; i < motions_.size(); ++i) {
        MOCAPDB_RETURN_IF_ERROR(sink(static_cast<int64_t>(i + 1), 1000 + i, motions_[i]));
      }
      return Status::Ok();
    });
  }
  std::vector<FeatureSequence> motions_;
};

TEST(WindowCountTest, CountsAndStartsByHand) {
  // 40 rows, windows of 16 every 8 rows: starts 0, 8, 16, 24 (the last ends at row 39).
  EXPECT_EQ(WindowCount(40, 16), 4);
  EXPECT_EQ(WindowStart(40, 16, 3), 24);
  // 45 rows: 0, 8, 16, 24 and one more ending at the last row, starting at 29.
  EXPECT_EQ(WindowCount(45, 16), 5);
  EXPECT_EQ(WindowStart(45, 16, 3), 24);
  EXPECT_EQ(WindowStart(45, 16, 4), 29);
  EXPECT_EQ(WindowCount(16, 16), 1);
  EXPECT_EQ(WindowCount(15, 16), 0);
  EXPECT_EQ(WindowCount(0, 16), 0);
}

TEST_F(WindowIndexTest, ScaleIsTheLargestWindowNotLongerThanTheQuery) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll(ExactOptions()));
  EXPECT_EQ(index.ScaleFor(15), 0);
  EXPECT_EQ(index.ScaleFor(16), 16);
  EXPECT_EQ(index.ScaleFor(31), 16);
  EXPECT_EQ(index.ScaleFor(40), 32);
  EXPECT_EQ(index.ScaleFor(512), 512);
  EXPECT_EQ(index.ScaleFor(5000), 512);
  EXPECT_EQ(index.motions(), 40);
  // Every motion has 150..540 rows: windows at 16..512 as WindowCount says.
  int64_t expected = 0;
  for (const auto& m : motions_) {
    for (int w = 16; w <= 512; w *= 2) expected += WindowCount(m.length(), w);
  }
  EXPECT_EQ(index.windows(), expected);
}

TEST_F(WindowIndexTest, PieceAtAWindowStartIsFoundAtDistanceZero) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll(ExactOptions()));
  // 32 rows from row 48 of motion 8 (index 7): 48 is a start of its 32-row windows (every 16).
  const FeatureSequence piece = Rows(motions_[7], 48, 32, 0, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto nearest, index.NearestMotions(piece, 3, kAll));
  ASSERT_EQ(nearest.size(), 3u);
  EXPECT_EQ(nearest[0].first, 8);
  EXPECT_NEAR(nearest[0].second, 0.0f, 1e-3f);
  EXPECT_GT(nearest[1].second, 0.1f);
  EXPECT_LE(nearest[0].second, nearest[1].second);
  EXPECT_LE(nearest[1].second, nearest[2].second);
}

TEST_F(WindowIndexTest, NoisyPiecesCutAnywhereFindTheirMotion) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll({}));  // approximate trees
  std::mt19937 rng(7);
  int top1 = 0, top5 = 0;
  const int queries = 60;
  for (int q = 0; q < queries; ++q) {
    const int m = static_cast<int>(rng() % motions_.size());
    const int length = 20 + static_cast<int>(rng() % 100);
    const int first = static_cast<int>(rng() % (motions_[m].length() - length + 1));
    const FeatureSequence piece = Rows(motions_[m], first, length, 0.02f, q);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto nearest, index.NearestMotions(piece, 5, kAll));
    ASSERT_EQ(nearest.size(), 5u);
    top1 += nearest[0].first == m + 1 ? 1 : 0;
    for (const auto& [id, d] : nearest) top5 += id == m + 1 ? 1 : 0;
  }
  EXPECT_GE(top1, queries * 9 / 10);
  EXPECT_GE(top5, queries * 19 / 20);
}

TEST_F(WindowIndexTest, FilterAndLengthRuleAreRespected) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll(ExactOptions()));
  const FeatureSequence piece = Rows(motions_[7], 48, 32, 0, 1);
  // Without motion 8 and with even ids only.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto even, index.NearestMotions(piece, 50, [](int64_t id) {
    return id % 2 == 0 && id != 8;
  }));
  EXPECT_EQ(even.size(), 19u);  // 20 even ids, 8 left out
  for (const auto& [id, d] : even) EXPECT_TRUE(id % 2 == 0 && id != 8) << id;
  // A query of 300 rows: only motions of >= 300 rows (index >= 15: 150 + 10 i >= 300).
  const FeatureSequence longer = Rows(motions_[30], 0, 300, 0, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto nearest, index.NearestMotions(longer, 100, kAll));
  EXPECT_EQ(nearest.size(), 25u);
  EXPECT_EQ(nearest[0].first, 31);
  for (const auto& [id, d] : nearest) EXPECT_GE(id, 16);
  // Too short for the smallest window, or k = 0: nothing (the caller scans).
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto none,
                               index.NearestMotions(Rows(motions_[0], 0, 15, 0, 1), 5, kAll));
  EXPECT_TRUE(none.empty());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(none, index.NearestMotions(piece, 0, kAll));
  EXPECT_TRUE(none.empty());
}

TEST_F(WindowIndexTest, BuildEqualsAddAndRemoveForgetsAMotion) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex built, BuildAll(ExactOptions()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex added,
                               WindowIndex::Create(Sample(motions_), ExactOptions()));
  for (size_t i = 0; i < motions_.size(); ++i) {
    ASSERT_THAT(added.Add(static_cast<int64_t>(i + 1), 1000 + i, motions_[i]), IsOk());
  }
  EXPECT_EQ(added.windows(), built.windows());
  EXPECT_EQ(added.Fingerprint(), built.Fingerprint());
  std::vector<int64_t> ids;
  std::vector<uint64_t> hashes;
  for (size_t i = 0; i < motions_.size(); ++i) {
    ids.push_back(static_cast<int64_t>(i + 1));
    hashes.push_back(1000 + i);
  }
  EXPECT_EQ(built.Fingerprint(), WindowIndex::FingerprintOf(ids, hashes));
  const FeatureSequence piece = Rows(motions_[12], 30, 70, 0.01f, 3);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto a, built.NearestMotions(piece, 10, kAll));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto b, added.NearestMotions(piece, 10, kAll));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[0].first, 13);

  ASSERT_THAT(added.Remove(13), IsOk());
  EXPECT_FALSE(added.Contains(13));
  EXPECT_EQ(added.motions(), 39);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto c, added.NearestMotions(piece, 10, kAll));
  for (const auto& [id, d] : c) EXPECT_NE(id, 13);
  EXPECT_EQ(c[0], a[1]);
  ids.erase(ids.begin() + 12);
  hashes.erase(hashes.begin() + 12);
  EXPECT_EQ(added.Fingerprint(), WindowIndex::FingerprintOf(ids, hashes));
  EXPECT_THAT(added.Remove(13),
              StatusIs(StatusCode::kNotFound, "window index: motion 13 is not indexed"));
  // Added again with another hash: listed with it.
  ASSERT_THAT(added.Add(13, 77, motions_[12]), IsOk());
  EXPECT_EQ(added.ContentHash(13), 77u);
}

TEST_F(WindowIndexTest, SerializeRoundTripsAndCorruptionIsCaught) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll({}));
  ASSERT_THAT(index.Remove(5), IsOk());  // dead points in the stored trees
  const std::vector<std::string> parts = index.Serialize();
  ASSERT_EQ(parts.size(), 7u);  // the header and 6 scales
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex loaded,
                               WindowIndex::Deserialize(parts[0], WindowIndexOptions{}.index));
  EXPECT_EQ(loaded.Fingerprint(), index.Fingerprint());
  EXPECT_EQ(loaded.MotionIds(), index.MotionIds());
  EXPECT_EQ(loaded.ContentHash(6), 1005u);
  EXPECT_EQ(loaded.pose_dims(), 9);
  EXPECT_EQ(loaded.windows(), 0);
  // Scales load on demand: a 40-row query needs scale 1 (windows of 32).
  const FeatureSequence piece = Rows(motions_[4], 10, 40, 0.01f, 1);
  EXPECT_EQ(loaded.ScaleOf(40), 1);
  EXPECT_THAT(loaded.NearestMotions(piece, 3, kAll).status(),
              StatusIs(StatusCode::kInvalidArgument, "window index: scale 1 is not loaded"));
  ASSERT_THAT(loaded.LoadScale(1, parts[2]), IsOk());
  EXPECT_TRUE(loaded.ScaleLoaded(1));
  EXPECT_FALSE(loaded.ScaleLoaded(0));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto a, index.NearestMotions(piece, 8, kAll));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto b, loaded.NearestMotions(piece, 8, kAll));
  EXPECT_EQ(a, b);
  EXPECT_THAT(loaded.Remove(6),
              StatusIs(StatusCode::kInvalidArgument, "window index: scale 0 is not loaded"));
  for (int s = 0; s < loaded.scales(); ++s) ASSERT_THAT(loaded.LoadScale(s, parts[1 + s]), IsOk());
  EXPECT_EQ(loaded.windows(), index.windows());
  for (int q = 0; q < 5; ++q) {
    const FeatureSequence p = Rows(motions_[3 * q + 1], 10 + q, 40 + 20 * q, 0.01f, q);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto x, index.NearestMotions(p, 8, kAll));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto y, loaded.NearestMotions(p, 8, kAll));
    EXPECT_EQ(x, y);
  }
  EXPECT_EQ(loaded.Serialize(), parts);

  const std::string& header = parts[0];
  std::string flipped = header;
  flipped[header.size() / 2] ^= 0x20;
  EXPECT_THAT(WindowIndex::Deserialize(flipped, {}).status(),
              StatusIs(StatusCode::kCorruption, "window index: checksum mismatch"));
  std::string magic = header;
  magic[0] = 'X';
  EXPECT_THAT(WindowIndex::Deserialize(magic, {}).status(),
              StatusIs(StatusCode::kCorruption, "window index: wrong magic"));
  for (size_t cut : {size_t{0}, size_t{7}, size_t{55}, header.size() / 3, header.size() - 1}) {
    EXPECT_THAT(WindowIndex::Deserialize(std::string_view(header).substr(0, cut), {}).status(),
                StatusIs(StatusCode::kCorruption, "window index: "))
        << cut;
  }
  // A damaged scale, and one scale's bytes given for another.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex fresh,
                               WindowIndex::Deserialize(parts[0], WindowIndexOptions{}.index));
  std::string scale = parts[3];
  scale[scale.size() / 2] ^= 0x01;
  EXPECT_THAT(fresh.LoadScale(2, scale),
              StatusIs(StatusCode::kCorruption, "window index: scale 2: coarse index: checksum"));
  EXPECT_THAT(fresh.LoadScale(2, parts[2]),
              StatusIs(StatusCode::kCorruption, "window index: scale 2: "));
  EXPECT_FALSE(fresh.ScaleLoaded(2));
  // No such scale.
  EXPECT_THAT(fresh.LoadScale(7, parts[1]),
              StatusIs(StatusCode::kInvalidArgument, "window index: no scale 7"));
}

TEST_F(WindowIndexTest, ErrorsSayWhatIsWrong) {
  WindowIndexOptions bad;
  bad.min_window = 10;
  EXPECT_THAT(
      WindowIndex::Create(Sample(motions_), bad).status(),
      StatusIs(StatusCode::kInvalidArgument,
               "window index options: min_window must be a multiple of segments (4), got 10"));
  bad = {};
  bad.scales = 13;
  EXPECT_THAT(WindowIndex::Create(Sample(motions_), bad).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "window index options: scales must be in 1..12, got 13"));
  EXPECT_THAT(WindowIndex::Create(Eigen::MatrixXf(0, 9), {}).status(),
              StatusIs(StatusCode::kInvalidArgument, "window index: the PCA sample is empty"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(WindowIndex index, BuildAll({}));
  EXPECT_THAT(index.Add(3, 0, motions_[0]),
              StatusIs(StatusCode::kInvalidArgument, "window index: motion 3 is already indexed"));
  EXPECT_THAT(index.Add(99, 0, RandomWalk(50, 8, 1)),
              StatusIs(StatusCode::kInvalidArgument,
                       "window index: motion 99 has rows of 8 values, the index holds 9"));
  FeatureSequence nan = RandomWalk(50, 9, 1);
  nan.features(3, 4) = std::nanf("");
  EXPECT_THAT(index.Add(99, 0, nan),
              StatusIs(StatusCode::kInvalidArgument,
                       "window index: motion 99 has a value that is not finite"));
  EXPECT_THAT(index.NearestMotions(nan, 3, kAll).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "window index: the query has a value that is not finite"));
  EXPECT_FALSE(index.Contains(99));
  // A short motion is listed without windows.
  const int64_t before = index.windows();
  ASSERT_THAT(index.Add(100, 5, RandomWalk(10, 9, 2)), IsOk());
  EXPECT_TRUE(index.Contains(100));
  EXPECT_EQ(index.windows(), before);
}

}  // namespace
}  // namespace mocapdb::engine
