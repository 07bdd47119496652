// Tests of stored preparation in the archive (storage/archive.h, schema v3): configurations
// (insert, reuse, current), prepared rows written in the same transaction as the motion (a
// failing preparation leaves no motion and no row; an update in place drops old rows), batch
// writes, missing rows, loading by ids, cascades on removal, and the persisted index blob.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using testing::IsOk;
using testing::StatusIs;

OpenOptions Create() {
  OpenOptions options;
  options.create_if_missing = true;
  return options;
}

class ArchivePreparedTest : public testing::BothBackendsTest {};
INSTANTIATE_TEST_SUITE_P(Backends, ArchivePreparedTest, testing::BothBackends(),
                         testing::BackendName);

StoredPreparation Row(int64_t config, std::string bytes, std::vector<float> summary,
                      int64_t motion = 0) {
  StoredPreparation row;
  row.motion_id = motion;
  row.configuration_id = config;
  row.sequences = std::move(bytes);
  row.summary = std::move(summary);
  return row;
}

TEST_P(ArchivePreparedTest, ConfigurationsAreReusedByKeyAndOneIsCurrent) {
  Archive archive = OpenNew();
  EXPECT_THAT(archive.CurrentConfiguration().status(),
              StatusIs(StatusCode::kNotFound, "no current configuration"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration a, archive.SetCurrentConfiguration("key-a"));
  EXPECT_EQ(a.id, 1);
  EXPECT_TRUE(a.current);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration b, archive.SetCurrentConfiguration("key-b"));
  EXPECT_EQ(b.id, 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration again, archive.SetCurrentConfiguration("key-a"));
  EXPECT_EQ(again.id, 1);  // same key, same id
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration current, archive.CurrentConfiguration());
  EXPECT_EQ(current.id, 1);
  EXPECT_EQ(current.key, "key-a");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Configuration> all, archive.Configurations());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_TRUE(all[0].current);
  EXPECT_FALSE(all[1].current);
  EXPECT_THAT(archive.SetCurrentConfiguration("").status(),
              StatusIs(StatusCode::kInvalidArgument, "empty configuration key"));
}

TEST_P(ArchivePreparedTest, PutStoresThePreparationInTheSameTransaction) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(testing::MakeMotion("m", 4), "h1",
                                                          Row(config.id, "SEQ", {1.5f, -2.0f})));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto rows, archive.LoadPreparations(config.id, nullptr, true));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].motion_id, put.id);
  EXPECT_EQ(rows[0].sequences, "SEQ");
  EXPECT_THAT(rows[0].summary, ElementsAre(1.5f, -2.0f));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto missing, archive.MissingPreparations(config.id));
  EXPECT_TRUE(missing.empty());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration current, archive.CurrentConfiguration());
  EXPECT_EQ(current.prepared, 1);
}

TEST_P(ArchivePreparedTest, FailingPreparationLeavesNoMotionAndNoRow) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  const std::string before = Dump(archive);
  EXPECT_THAT(archive.Put(testing::MakeMotion("m", 4), "h1", Row(config.id + 5, "S", {1})),
              StatusIs(StatusCode::kInvalidArgument, "preparation: no configuration 6"));
  EXPECT_THAT(archive.Put(testing::MakeMotion("m", 4), "h1", Row(config.id, "S", {})),
              StatusIs(StatusCode::kInvalidArgument, "preparation: empty summary"));
  EXPECT_EQ(Dump(archive), before);
  EXPECT_EQ(archive.motion_count(), 0);
}

TEST_P(ArchivePreparedTest, UpdateInPlaceReplacesRowsOfEveryConfiguration) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration old_config, archive.SetCurrentConfiguration("old"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult first, archive.Put(testing::MakeMotion("m", 4), "h1",
                                                            Row(old_config.id, "A", {1})));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("new"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult second, archive.Put(testing::MakeMotion("m", 5, 2.0f),
                                                             "h2", Row(config.id, "B", {2})));
  EXPECT_EQ(second.kind, PutKind::kUpdated);
  EXPECT_EQ(second.id, first.id);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto stale, archive.LoadPreparations(old_config.id, nullptr, true));
  EXPECT_TRUE(stale.empty());  // made from the old frames: dropped
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto rows, archive.LoadPreparations(config.id, nullptr, true));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].sequences, "B");
  // A skipped Put (same content) writes nothing.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult skipped, archive.Put(testing::MakeMotion("m", 5, 2.0f),
                                                              "h2", Row(config.id, "C", {3})));
  EXPECT_EQ(skipped.kind, PutKind::kSkipped);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(rows, archive.LoadPreparations(config.id, nullptr, true));
  EXPECT_EQ(rows[0].sequences, "B");
}

TEST_P(ArchivePreparedTest, BatchWritesMissingRowsAndLoadingByIds) {
  Archive archive = OpenNew();
  std::vector<int64_t> ids;
  for (int i = 0; i < 3; ++i) {
    Motion m = testing::MakeMotion("m" + std::to_string(i), 3 + i, static_cast<float>(i));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(m, "h" + std::to_string(i)));
    ids.push_back(put.id);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto missing, archive.MissingPreparations(config.id));
  EXPECT_EQ(missing, ids);
  // One bad row fails the whole batch.
  EXPECT_THAT(
      archive.PutPreparations({Row(config.id, "X", {1}, ids[0]), Row(config.id, "Y", {1}, 999)}),
      StatusIs(StatusCode::kInvalidArgument, "motion 999: preparation: no motion 999"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(missing, archive.MissingPreparations(config.id));
  EXPECT_EQ(missing.size(), 3u);
  ASSERT_THAT(archive.PutPreparations(
                  {Row(config.id, "X", {1}, ids[0]), Row(config.id, "Z", {3, 4}, ids[2])}),
              IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(missing, archive.MissingPreparations(config.id));
  EXPECT_THAT(missing, ElementsAre(ids[1]));
  const std::vector<int64_t> want = {ids[2], ids[1], ids[0]};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto rows, archive.LoadPreparations(config.id, &want, false));
  ASSERT_EQ(rows.size(), 2u);  // ids[1] has no row
  EXPECT_EQ(rows[0].motion_id, ids[2]);
  EXPECT_THAT(rows[0].summary, ElementsAre(3.0f, 4.0f));
  EXPECT_TRUE(rows[0].sequences.empty());  // not read
  EXPECT_EQ(rows[1].motion_id, ids[0]);
  // Removing a motion removes its rows.
  ASSERT_THAT(archive.Remove({ids[0]}), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(rows, archive.LoadPreparations(config.id, nullptr, false));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].motion_id, ids[2]);
}

// LoadSequencePrefixes: each row's blob cut where prefix_length says, from a head of the asked
// size, for blobs shorter than the head, within it, and spanning many pages; rows in the order
// of the ids, an id without a row left out, no summaries.
TEST_P(ArchivePreparedTest, SequencePrefixesAreTheBlobsCutWherePrefixLengthSays) {
  Archive archive = OpenNew();
  std::vector<int64_t> ids;
  for (int i = 0; i < 4; ++i) {
    Motion m = testing::MakeMotion("m" + std::to_string(i), 3 + i, static_cast<float>(i));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(m, "h" + std::to_string(i)));
    ids.push_back(put.id);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  // Blob i: its first 8 bytes the decimal prefix length wanted, then a byte pattern.
  auto blob = [](size_t size, size_t want) {
    std::string out(size, '\0');
    for (size_t k = 0; k < size; ++k) out[k] = static_cast<char>('a' + (k * 7 + size) % 26);
    const std::string head = std::to_string(want) + std::string(8, ' ');
    out.replace(0, std::min<size_t>(8, size), head.substr(0, std::min<size_t>(8, size)));
    return out;
  };
  const std::vector<std::string> blobs = {blob(300000, 150000), blob(5, 3), blob(5000, 70),
                                          blob(90000, 999999)};
  std::vector<StoredPreparation> rows;
  for (int i = 0; i < 3; ++i) rows.push_back(Row(config.id, blobs[i], {1, 2}, ids[i]));
  ASSERT_THAT(archive.PutPreparations(rows), IsOk());
  std::vector<std::pair<size_t, size_t>> seen;  // (head size, blob size) per call
  const Archive::PrefixLength prefix = [&](std::string_view head, size_t size) -> size_t {
    seen.emplace_back(head.size(), size);
    size_t want = 0;
    for (char c : head.substr(0, std::min<size_t>(8, head.size()))) {
      if (c >= '0' && c <= '9') want = want * 10 + static_cast<size_t>(c - '0');
    }
    return want;
  };
  const std::vector<int64_t> want = {ids[2], ids[3], ids[0], ids[1]};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto got,
                               archive.LoadSequencePrefixes(config.id, want, 1024, prefix));
  ASSERT_EQ(got.size(), 3u);  // ids[3] has no row
  EXPECT_EQ(got[0].motion_id, ids[2]);
  EXPECT_EQ(got[0].sequences, blobs[2].substr(0, 70));  // within the head
  EXPECT_EQ(got[1].motion_id, ids[0]);
  EXPECT_EQ(got[1].sequences, blobs[0].substr(0, 150000));  // past the head, many pages
  EXPECT_EQ(got[2].motion_id, ids[1]);
  EXPECT_EQ(got[2].sequences, blobs[1].substr(0, 3));  // a blob shorter than the head
  for (const StoredPreparation& row : got) {
    EXPECT_TRUE(row.summary.empty());
    EXPECT_EQ(row.configuration_id, config.id);
  }
  EXPECT_THAT(
      seen, ElementsAre(std::pair<size_t, size_t>(1024, 5000),
                        std::pair<size_t, size_t>(1024, 300000), std::pair<size_t, size_t>(5, 5)));
  // A length past the end is cut to the blob.
  ASSERT_THAT(archive.PutPreparations({Row(config.id, blobs[3], {1}, ids[3])}), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(got, archive.LoadSequencePrefixes(config.id, {ids[3]}, 16, prefix));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].sequences, blobs[3]);
}

TEST_P(ArchivePreparedTest, IndexBlobRoundTripsPerConfiguration) {
  const std::string path = store_.location();
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
    EXPECT_THAT(archive.LoadIndex(config.id).status(),
                StatusIs(StatusCode::kNotFound, "no stored index for configuration 1"));
    StoredIndex index;
    index.configuration_id = config.id;
    index.fingerprint = 0xfedcba9876543210ULL;
    index.points = 7;
    index.data = std::string("\0\1binary", 8);
    ASSERT_THAT(archive.SaveIndex(index), IsOk());
    index.configuration_id = 42;
    EXPECT_THAT(archive.SaveIndex(index),
                StatusIs(StatusCode::kInvalidArgument, "coarse index: no configuration 42"));
  }
  OpenOptions read;
  read.read_only = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, read));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(StoredIndex loaded, archive.LoadIndex(1));
  EXPECT_EQ(loaded.fingerprint, 0xfedcba9876543210ULL);
  EXPECT_EQ(loaded.points, 7);
  EXPECT_EQ(loaded.data, std::string("\0\1binary", 8));
  EXPECT_THAT(archive.SaveIndex(loaded), StatusIs(StatusCode::kNotSupported, "read-only"));
  EXPECT_THAT(archive.SetCurrentConfiguration("x").status(),
              StatusIs(StatusCode::kNotSupported, "read-only"));
}

}  // namespace
}  // namespace mocapdb
