// Tests of Archive's transaction guarantees (storage/archive.h): a Put that fails inside its
// transaction (a trigger installed by the test RAISEs on insert into labels) leaves every table
// exactly as before, for both an insert and an update in place; and a second handle on the same
// file (WAL) sees either none or all of each concurrent Put.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <thread>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using testing::IsOk;
using testing::StatusIs;

OpenOptions Create() {
  OpenOptions options;
  options.create_if_missing = true;
  return options;
}

// Makes every insert of a label with key 'boom' fail, after the motion, skeleton and frames rows
// of the same Put were already written.
void InstallFailingTrigger(sqlite3* db) {
  testing::ExecOrFail(db,
                      "CREATE TRIGGER fail_on_boom BEFORE INSERT ON labels WHEN NEW.key = 'boom' "
                      "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
}

TEST(ArchiveTransactionTest, FailedInsertLeavesArchiveIdentical) {
  testing::ScratchDir dir;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", Create()));
  Motion kept = testing::MakeMotion("kept", 3);
  kept.labels = {{"content", "walk"}};
  ASSERT_THAT(archive.Put(kept, "h0"), IsOk());
  InstallFailingTrigger(archive.raw_handle());
  const std::string before = testing::DumpArchive(archive.raw_handle());

  // A new skeleton too, so that a skeleton row is among what must be rolled back.
  Motion doomed = testing::MakeMotion("doomed", 4, 3.0f, /*chest_height=*/20.0);
  doomed.labels = {{"a", "1"}, {"boom", "x"}, {"z", "2"}};
  EXPECT_THAT(archive.Put(doomed, "h1"),
              StatusIs(StatusCode::kInvalidArgument, ": put doomed: injected failure"));
  EXPECT_EQ(testing::DumpArchive(archive.raw_handle()), before);
  EXPECT_EQ(archive.motion_count(), 1);
  // The handle is usable afterwards (no transaction left open).
  doomed.labels.erase("boom");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(doomed, "h1"));
  EXPECT_EQ(put.kind, PutKind::kInserted);
}

TEST(ArchiveTransactionTest, FailedUpdateLeavesArchiveIdentical) {
  testing::ScratchDir dir;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", Create()));
  Motion original = testing::MakeMotion("walk", 3);
  original.labels = {{"content", "walk"}, {"style", "normal"}};
  ASSERT_THAT(archive.Put(original, "v1"), IsOk());
  InstallFailingTrigger(archive.raw_handle());
  const std::string before = testing::DumpArchive(archive.raw_handle());

  Motion changed = testing::MakeMotion("walk", 8, 7.0f, /*chest_height=*/30.0);
  changed.labels = {{"boom", "x"}};
  EXPECT_THAT(archive.Put(changed, "v2"),
              StatusIs(StatusCode::kInvalidArgument, "injected failure"));
  EXPECT_EQ(testing::DumpArchive(archive.raw_handle()), before);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(1));
  EXPECT_EQ(loaded.positions, original.positions);
  EXPECT_EQ(loaded.labels, original.labels);
}

TEST(ArchiveTransactionTest, FailedPutSeenFromAnotherHandleIsInvisible) {
  testing::ScratchDir dir;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive writer, Archive::Open(dir / "a.mocapdb", Create()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(dir / "a.mocapdb", OpenOptions()));
  InstallFailingTrigger(writer.raw_handle());
  Motion doomed = testing::MakeMotion("doomed", 2);
  doomed.labels = {{"boom", "x"}};
  EXPECT_THAT(writer.Put(doomed, "h"), StatusIs(StatusCode::kInvalidArgument, "injected"));
  EXPECT_EQ(reader.motion_count(), 0);
  EXPECT_EQ(testing::CountRows(reader.raw_handle(), "skeletons"), 0);
  EXPECT_EQ(testing::CountRows(reader.raw_handle(), "frames"), 0);
}

// Motion `k` of the concurrent test: every position, and label "k", encode k; labels "a".."c"
// are all present or none.
Motion VersionedMotion(int k) {
  Motion motion = testing::MakeMotion("m" + std::to_string(k % 5), 3 + k % 7);
  motion.source = "/captures/m" + std::to_string(k % 5) + ".bvh";  // 5 sources: inserts, updates
  motion.positions.setConstant(static_cast<float>(k));
  motion.labels = {{"a", "1"}, {"b", "2"}, {"c", "3"}, {"k", std::to_string(k)}};
  return motion;
}

TEST(ArchiveTransactionTest, ConcurrentReaderSeesNoneOrAllOfEachPut) {
  testing::ScratchDir dir;
  const auto path = dir / "a.mocapdb";
  { ASSERT_THAT(Archive::Open(path, Create()), IsOk()); }
  constexpr int kPuts = 60;
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::thread writer_thread([&] {
    Result<Archive> writer = Archive::Open(path, OpenOptions());
    if (!writer.ok()) {
      ++failures;
      done = true;
      return;
    }
    for (int k = 0; k < kPuts; ++k) {
      if (!writer->Put(VersionedMotion(k), "hash-" + std::to_string(k)).ok()) ++failures;
    }
    done = true;
  });

  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(path, OpenOptions()));
  int snapshots = 0;
  int64_t motions_seen = 0;
  while (!done || snapshots < 3) {
    ++snapshots;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> infos, reader.List());
    ASSERT_LE(infos.size(), 5u);
    for (const MotionInfo& info : infos) {
      ++motions_seen;
      ASSERT_EQ(info.labels.size(), 4u) << "motion " << info.id;
      const int k = std::stoi(info.labels.at("k"));
      EXPECT_EQ(info.content_hash, "hash-" + std::to_string(k));
      EXPECT_EQ(info.frame_count, 3 + k % 7);
      // Load is its own snapshot: the motion may have been updated since the List, but its
      // frames must match its own labels and counts.
      MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, reader.Load(info.id));
      const int loaded_k = std::stoi(motion.labels.at("k"));
      EXPECT_GE(loaded_k, k);
      EXPECT_EQ(motion.frame_count, 3 + loaded_k % 7);
      EXPECT_TRUE((motion.positions.array() == static_cast<float>(loaded_k)).all())
          << "motion " << info.id << " frames of another version than its labels";
    }
  }
  writer_thread.join();
  RecordProperty("snapshots", snapshots);
  RecordProperty("motions_seen", static_cast<int>(motions_seen));
  EXPECT_EQ(failures, 0);
  EXPECT_GT(motions_seen, 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> final_infos, reader.List());
  ASSERT_EQ(final_infos.size(), 5u);
  for (const MotionInfo& info : final_infos) {
    EXPECT_GE(std::stoi(info.labels.at("k")), kPuts - 5);
  }
}

}  // namespace
}  // namespace mocapdb
