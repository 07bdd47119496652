// Tests for engine/prepared_codec.h: exact round trips (synthetic and a real Bandai walk) and
// rejection of corrupt blobs: every truncation, wrong magic and version, bad sizes and values.
#include "engine/prepared_codec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "importers/bvh_reader.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

Prepared SmallPrepared() {
  Skeleton s;
  for (const char* name : {"Hips", "Spine", "Head"}) {
    s.joints.push_back(Joint{name, s.joint_count() - 1, {0, 1, 0}, {}, false});
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-3, 3);
  PoseMatrix p(9, 9);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.data()[i] = u(rng);
  PrepareOptions o = PositionsPreset();  // the rig has no hips for the trajectory
  o.feature = FeatureKind::kBoth;
  o.width = 1;
  Result<Prepared> r = Prepare(s, p, 30, o);
  EXPECT_THAT(r, IsOk());
  return std::move(r).value();
}

void ExpectSame(const FeatureSequence& a, const FeatureSequence& b) {
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.norms, b.norms);
  EXPECT_EQ(a.source_frames, b.source_frames);
  EXPECT_EQ(a.frame_rate_hz, b.frame_rate_hz);
}

void ExpectSame(const Prepared& a, const Prepared& b) {
  EXPECT_EQ(a.joints, b.joints);
  ExpectSame(a.poses, b.poses);
  ExpectSame(a.features, b.features);
}

template <typename T>
void Poke(std::string* bytes, size_t offset, T value) {
  std::memcpy(bytes->data() + offset, &value, sizeof(T));  // the tests run little-endian
}

TEST(PreparedCodecTest, RoundTripIsExact) {
  const Prepared p = SmallPrepared();
  const std::string bytes = EncodePrepared(p);
  // 12 + 4 * 3 joints + two sequences (20 + 4R(1 + C)): poses 9 x 9, features 5 x 45.
  EXPECT_EQ(bytes.size(), 12u + 12u + (20u + 4u * 9 * 10) + (20u + 4u * 5 * 46));
  EXPECT_EQ(bytes.substr(0, 4), "MCPR");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared back, DecodePrepared(bytes));
  ExpectSame(p, back);
  EXPECT_EQ(EncodePrepared(back), bytes);
}

// Version 2 (written now) keeps the features first; version 1 (archives written before) the
// poses first. Both decode to the same Prepared.
TEST(PreparedCodecTest, BothVersionsDecodeToTheSame) {
  const Prepared p = SmallPrepared();
  const std::string v2 = EncodePrepared(p), v1 = EncodePrepared(p, 1);
  ASSERT_EQ(v1.size(), v2.size());
  EXPECT_EQ(v2[4], 2);
  EXPECT_EQ(v1[4], 1);
  std::uint32_t first_rows = 0;
  std::memcpy(&first_rows, v2.data() + 24, 4);
  EXPECT_EQ(first_rows, 5u);  // the 5 keypoint rows come first in version 2
  std::memcpy(&first_rows, v1.data() + 24, 4);
  EXPECT_EQ(first_rows, 9u);  // the 9 poses in version 1
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared from_v1, DecodePrepared(v1));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared from_v2, DecodePrepared(v2));
  ExpectSame(p, from_v1);
  ExpectSame(p, from_v2);
  EXPECT_EQ(EncodePrepared(from_v1, 1), v1);
}

// The features alone: from the prefix PreparedPrefixBytes names (version 2: the header, the
// joints and the features, nothing of the poses), or from a whole version 1 blob.
TEST(PreparedCodecTest, FeaturesAloneFromAPrefix) {
  const Prepared p = SmallPrepared();
  const std::string v2 = EncodePrepared(p), v1 = EncodePrepared(p, 1);
  const size_t prefix = PreparedPrefixBytes(v2, v2.size(), PreparedParts::kFeatures);
  EXPECT_EQ(prefix, 12u + 12u + 20u + 4u * 5 * 46);
  EXPECT_EQ(PreparedPrefixBytes(v2.substr(0, 40), v2.size(), PreparedParts::kFeatures), prefix);
  EXPECT_EQ(PreparedPrefixBytes(v2, v2.size(), PreparedParts::kAll), v2.size());
  EXPECT_EQ(PreparedPrefixBytes(v1, v1.size(), PreparedParts::kFeatures), v1.size());
  // A head too short to place the features, or not a version 2 blob: all of it.
  EXPECT_EQ(PreparedPrefixBytes(v2.substr(0, 30), v2.size(), PreparedParts::kFeatures), v2.size());
  EXPECT_EQ(PreparedPrefixBytes("junk", 4, PreparedParts::kFeatures), 4u);
  // A header claiming more rows than the blob holds: never more than the blob.
  std::string big = v2;
  Poke<std::uint32_t>(&big, 24, 1000000);
  EXPECT_EQ(PreparedPrefixBytes(big, big.size(), PreparedParts::kFeatures), big.size());
  for (const std::string_view bytes :
       {std::string_view(v2).substr(0, prefix), std::string_view(v2), std::string_view(v1)}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared back, DecodePrepared(bytes, PreparedParts::kFeatures));
    ExpectSame(p.features, back.features);
    EXPECT_EQ(back.joints, p.joints);
    EXPECT_TRUE(back.poses.empty());
  }
  // The prefix is not a whole blob, and every shorter prefix fails for the features too.
  EXPECT_THAT(DecodePrepared(v2.substr(0, prefix)),
              StatusIs(StatusCode::kCorruption, "truncated: poses header"));
  for (size_t n = 0; n < prefix; ++n) {
    EXPECT_THAT(DecodePrepared(v2.substr(0, n), PreparedParts::kFeatures),
                StatusIs(StatusCode::kCorruption, "prepared blob: truncated"))
        << n;
  }
  // The features are checked as in a whole decode.
  std::string bad = v2;
  Poke<float>(&bad, 44 + 4 * 5 + 8, NAN);
  EXPECT_THAT(DecodePrepared(bad, PreparedParts::kFeatures),
              StatusIs(StatusCode::kCorruption, "features: a feature value is NaN"));
}

TEST(PreparedCodecTest, RoundTripOfEmptyFeatures) {
  Prepared p;
  p.joints = {0};
  p.poses = MakeSequence(FeatureMatrix::Zero(1, 3), 30);
  p.features.features.resize(0, 3);
  p.features.frame_rate_hz = 30;
  p.features.source_frames = 1;
  ComputeNorms(&p.features);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared back, DecodePrepared(EncodePrepared(p)));
  ExpectSame(p, back);
}

TEST(PreparedCodecTest, RealWalkRoundTrip) {
  const std::string path =
      std::string(MOCAPDB_SHARED_DATA) + "/bandai-namco-1/data/dataset-1_walk_normal_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(path);
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(text.str(), path));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(m, PrepareOptions{}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared back, DecodePrepared(EncodePrepared(p)));
  ExpectSame(p, back);
}

TEST(PreparedCodecTest, EveryTruncationIsRejected) {
  // Every truncation of either version; then the messages at version 1's offsets.
  for (const std::uint32_t version : {1u, 2u}) {
    const std::string bytes = EncodePrepared(SmallPrepared(), version);
    for (size_t n = 0; n < bytes.size(); ++n) {
      EXPECT_THAT(DecodePrepared(std::string_view(bytes).substr(0, n)),
                  StatusIs(StatusCode::kCorruption, "prepared blob: truncated"))
          << n;
    }
  }
  const std::string bytes = EncodePrepared(SmallPrepared(), 1);
  for (size_t n = 0; n < bytes.size(); ++n) {
    EXPECT_THAT(DecodePrepared(std::string_view(bytes).substr(0, n)),
                StatusIs(StatusCode::kCorruption, "prepared blob: truncated"))
        << n;
  }
  EXPECT_THAT(DecodePrepared(bytes.substr(0, 30)),
              StatusIs(StatusCode::kCorruption, "truncated: poses header needs 44 bytes, has 30"));
  EXPECT_THAT(DecodePrepared(bytes + "x"),
              StatusIs(StatusCode::kCorruption, "1 bytes after the end"));
}

TEST(PreparedCodecTest, BadHeaderAndSizes) {
  // Offsets of version 1 (poses first), which archives written before still hold.
  const std::string good = EncodePrepared(SmallPrepared(), 1);
  std::string bad = good;
  bad[0] = 'X';
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "bad magic"));
  bad = good;
  Poke<std::uint32_t>(&bad, 4, 3);
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "unsupported version 3"));
  bad = good;
  Poke<std::uint32_t>(&bad, 8, 1000000);  // joint count
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "1000000 joints needs"));
  bad = good;
  Poke<std::int32_t>(&bad, 16, 0);  // joints 0, 0, 2
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "not ascending"));
  bad = good;
  Poke<std::uint32_t>(&bad, 24, 0xFFFFFFFFu);  // pose rows
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "is too large"));
  bad = good;
  Poke<std::uint32_t>(&bad, 24, 1000);  // pose rows, fits 32 bits but not the blob
  EXPECT_THAT(DecodePrepared(bad),
              StatusIs(StatusCode::kCorruption, "truncated: poses (1000 x 9)"));
  bad = good;
  Poke<std::uint32_t>(&bad, 28, 3);  // pose columns: 9 rows of 3 columns, then garbage
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "prepared blob"));
  bad = good;
  Poke<double>(&bad, 36, 0.0);  // pose frame rate
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "poses: frame rate 0"));
  bad = good;
  Poke<std::int32_t>(&bad, 44 + 4, 0);  // pose frames 0, 0, 2, ...
  EXPECT_THAT(DecodePrepared(bad),
              StatusIs(StatusCode::kCorruption, "poses: frame 0 at row 1 is not increasing"));
  bad = good;
  Poke<std::int32_t>(&bad, 32, 5);  // pose source_frames 5 < 9 frames
  EXPECT_THAT(DecodePrepared(bad), StatusIs(StatusCode::kCorruption, "within 0..4"));
  bad = good;
  Poke<float>(&bad, 44 + 36 + 8, NAN);  // a pose value
  EXPECT_THAT(DecodePrepared(bad),
              StatusIs(StatusCode::kCorruption, "poses: a feature value is NaN"));
}

TEST(PreparedCodecTest, PoseColumnsMustCoverTheJoints) {
  Prepared p = SmallPrepared();
  p.joints = {0, 1, 2, 3};
  EXPECT_THAT(DecodePrepared(EncodePrepared(p)),
              StatusIs(StatusCode::kCorruption, "poses have 9 columns, fewer than 3 x 4 joints"));
  // More columns than 3J are extension columns (velocities, trajectory): they round-trip.
  p = SmallPrepared();
  p.joints = {0, 1};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared back, DecodePrepared(EncodePrepared(p)));
  EXPECT_EQ(back.poses.features, p.poses.features);
  EXPECT_EQ(back.joints, p.joints);
}

}  // namespace
}  // namespace mocapdb::engine
