// Tests of Archive::PutGroups (storage/archive.h), the batched store of `import`: every motion as
// Put stores it, each group all or none, one result per group; on SQLite one transaction with a
// savepoint per group, a new archive's 16 KiB pages, and the WAL kept bounded while the
// checkpoints run on their own thread (internal/wal_checkpointer.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <string>
#include <vector>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using testing::StatusIs;

class ArchivePutGroupsTest : public testing::BothBackendsTest {};
INSTANTIATE_TEST_SUITE_P(Backends, ArchivePutGroupsTest, testing::BothBackends(),
                         testing::BackendName);

StoredPreparation Row(int64_t config, std::string bytes) {
  StoredPreparation row;
  row.configuration_id = config;
  row.sequences = std::move(bytes);
  row.summary = {1.0f, 2.0f};
  return row;
}

// Inserts, an update in place and a skip, each seeing what the earlier groups of the same call
// stored, with one PutResult per motion in order.
TEST_P(ArchivePutGroupsTest, StoresEveryGroupAsPutWould) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  const Motion a = testing::MakeMotion("a", 4);
  const Motion b = testing::MakeMotion("b", 5);
  const Motion a_again = testing::MakeMotion("a", 6, 3.0f);  // the same source, new frames
  const StoredPreparation row_a = Row(config.id, "A");
  const StoredPreparation row_b = Row(config.id, "B");
  const StoredPreparation row_a2 = Row(config.id, "A2");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<PutGroupResult> results,
      archive.PutGroups({{{&a, "ha", &row_a}, {&b, "hb", &row_b}},
                         {{&b, "hb", &row_b}},  // the same bytes again: skipped
                         {{&a_again, "ha2", &row_a2}}}));
  ASSERT_EQ(results.size(), 3u);
  for (const PutGroupResult& r : results) ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(results[0].puts.size(), 2u);
  EXPECT_EQ(results[0].puts[0].kind, PutKind::kInserted);
  EXPECT_EQ(results[0].puts[1].kind, PutKind::kInserted);
  const int64_t id_a = results[0].puts[0].id;
  const int64_t id_b = results[0].puts[1].id;
  EXPECT_NE(id_a, id_b);
  ASSERT_EQ(results[1].puts.size(), 1u);
  EXPECT_EQ(results[1].puts[0].kind, PutKind::kSkipped);
  EXPECT_EQ(results[1].puts[0].id, id_b);
  EXPECT_EQ(results[1].puts[0].note, "same content as motion " + std::to_string(id_b) + " (b)");
  ASSERT_EQ(results[2].puts.size(), 1u);
  EXPECT_EQ(results[2].puts[0].kind, PutKind::kUpdated);
  EXPECT_EQ(results[2].puts[0].id, id_a);

  EXPECT_EQ(archive.motion_count(), 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(id_a));
  EXPECT_EQ(loaded.frame_count, 6);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto rows, archive.LoadPreparations(config.id, nullptr, true));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].motion_id, id_a);
  EXPECT_EQ(rows[0].sequences, "A2");
  EXPECT_EQ(rows[1].sequences, "B");
}

// A group whose second motion fails (its preparation names no configuration) leaves nothing of
// itself; the groups before and after it are stored; a motion that fails validation fails its
// group before anything is written.
TEST_P(ArchivePutGroupsTest, AFailedGroupLeavesNothingAndTheOthersAreStored) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration("k"));
  const Motion first = testing::MakeMotion("first", 4);
  const Motion broken_1 = testing::MakeMotion("broken_1", 4);
  const Motion broken_2 = testing::MakeMotion("broken_2", 4);
  const Motion last = testing::MakeMotion("last", 4);
  Motion invalid = testing::MakeMotion("invalid", 4);
  invalid.frame_rate_hz = 0;
  const StoredPreparation good = Row(config.id, "S");
  const StoredPreparation unknown = Row(config.id + 8, "S");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<PutGroupResult> results,
      archive.PutGroups({{{&first, "h1", &good}},
                         {{&broken_1, "h2", &good}, {&broken_2, "h3", &unknown}},
                         {{&last, "h4", &good}, {&invalid, "h5", &good}},
                         {{&last, "h4", &good}}}));
  ASSERT_EQ(results.size(), 4u);
  EXPECT_TRUE(results[0].status.ok());
  EXPECT_THAT(results[1].status,
              StatusIs(StatusCode::kInvalidArgument,
                       "preparation: no configuration " + std::to_string(config.id + 8)));
  EXPECT_EQ(results[1].failed_motion, 1u);
  EXPECT_TRUE(results[1].puts.empty());
  EXPECT_THAT(results[2].status, StatusIs(StatusCode::kInvalidArgument, "invalid"));
  EXPECT_EQ(results[2].failed_motion, 1u);
  EXPECT_TRUE(results[3].status.ok());
  ASSERT_EQ(results[3].puts.size(), 1u);
  EXPECT_EQ(results[3].puts[0].kind, PutKind::kInserted);  // group 2 stored nothing of "last"
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> listed, archive.List());
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].name, "first");
  EXPECT_EQ(listed[1].name, "last");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto rows, archive.LoadPreparations(config.id, nullptr, false));
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_EQ(Count(archive, "labels"), 0);
}

TEST_P(ArchivePutGroupsTest, AReadOnlyArchiveStoresNoGroup) {
  { Archive created = OpenNew(); }
  OpenOptions options;
  options.read_only = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(store_.location(), options));
  const Motion m = testing::MakeMotion("m", 4);
  EXPECT_THAT(archive.PutGroups({{{&m, "h", nullptr}}}).status(),
              StatusIs(StatusCode::kNotSupported, "read-only"));
  EXPECT_EQ(archive.motion_count(), 0);
}

class SqlitePutGroupsTest : public ::testing::Test {
 protected:
  testing::ScratchDir dir_;
};

int64_t PageSize(const std::filesystem::path& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* stmt = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA page_size", -1, &stmt, nullptr);
  const int64_t size = sqlite3_step(stmt) == SQLITE_ROW ? sqlite3_column_int64(stmt, 0) : -1;
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return size;
}

// A new archive has 16 KiB pages; one of SQLite's default 4 KiB pages keeps them.
TEST_F(SqlitePutGroupsTest, ANewArchiveHas16KiBPagesAndAnOldOneKeepsItsOwn) {
  OpenOptions create;
  create.create_if_missing = true;
  const std::filesystem::path path = dir_ / "archive.mocapdb";
  { MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, create)); }
  EXPECT_EQ(PageSize(path), 16384);
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    testing::ExecOrFail(db, "PRAGMA journal_mode = DELETE");
    testing::ExecOrFail(db, "PRAGMA page_size = 4096");
    testing::ExecOrFail(db, "VACUUM");
    sqlite3_close(db);
  }
  ASSERT_EQ(PageSize(path), 4096);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, create));
  const Motion m = testing::MakeMotion("m", 30);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<PutGroupResult> results,
                               archive.PutGroups({{{&m, "h", nullptr}}}));
  ASSERT_TRUE(results[0].status.ok());
  EXPECT_EQ(archive.motion_count(), 1);
  EXPECT_EQ(PageSize(path), 4096);
}

// 184 MB through the WAL in 80 calls: the WAL file never grows beyond its bound (4,000 frames
// of 16 KiB) plus two calls' frames, because PutGroups waits for a checkpoint that lets the WAL
// start again; every motion is stored, and a second connection reads them.
TEST_F(SqlitePutGroupsTest, TheWalStaysBoundedWhileCheckpointsRunOnTheirOwnThread) {
  OpenOptions create;
  create.create_if_missing = true;
  const std::filesystem::path path = dir_ / "bulk.mocapdb";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, create));
  constexpr int kCalls = 80;
  constexpr int kMotions = 8;
  constexpr int kFrames = 4000;
  Motion last;
  uintmax_t call_bytes = 0;
  uintmax_t largest = 0;
  for (int c = 0; c < kCalls; ++c) {
    std::vector<Motion> motions;
    std::vector<std::string> hashes;
    for (int k = 0; k < kMotions; ++k) {
      const int i = c * kMotions + k;
      motions.push_back(testing::MakeMotion("m" + std::to_string(i), kFrames, 1.0f + i));
      hashes.push_back("h" + std::to_string(i));
    }
    std::vector<std::vector<PutRequest>> groups;
    for (int k = 0; k < kMotions; ++k) groups.push_back({PutRequest{&motions[k], hashes[k]}});
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<PutGroupResult> results, archive.PutGroups(groups));
    for (const PutGroupResult& r : results) ASSERT_TRUE(r.status.ok()) << r.status.message();
    std::error_code ec;
    largest = std::max(largest, std::filesystem::file_size(path.string() + "-wal", ec));
    call_bytes = kMotions * sizeof(float) *
                 (static_cast<uintmax_t>(motions[0].positions.size()) + motions[0].channels.size());
    last = std::move(motions.back());
  }
  const uintmax_t bound = 4000 * (16384 + 24) + 2 * call_bytes + (1u << 20);
  ASSERT_GT(kCalls * call_bytes, 2 * bound);  // the WAL would outgrow the bound without the wait
  EXPECT_GT(largest, 0u);
  EXPECT_LE(largest, bound) << "the WAL grew to " << largest << " bytes";
  OpenOptions read;
  read.read_only = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(path, read));
  EXPECT_EQ(reader.motion_count(), kCalls * kMotions);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, reader.Load(kCalls * kMotions));
  EXPECT_EQ(loaded.name, last.name);
  ASSERT_EQ(loaded.channels.size(), last.channels.size());
  for (size_t v = 0; v < last.channels.size(); ++v) {
    ASSERT_EQ(loaded.channels[v], static_cast<double>(static_cast<float>(last.channels[v])));
  }
}

}  // namespace
}  // namespace mocapdb
