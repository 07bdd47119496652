// Tests of Archive's transaction guarantees (storage/archive.h), on both backends (a SQLite file
// and a database on the tests' PostgreSQL cluster, a real server): a Put that fails inside its
// transaction (a trigger installed by the test raises on insert into labels) leaves every table
// exactly as before, for both an insert and an update in place; and a second handle on the same
// archive (SQLite's WAL, another PostgreSQL session) sees either none or all of each concurrent
// Put.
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

class ArchiveTransactionTest : public testing::BothBackendsTest {
 protected:
  // Makes every insert of a label with key 'boom' fail, after the motion, skeleton and frames
  // rows of the same Put were already written. On PostgreSQL a check_violation (what a
  // constraint raises: InvalidArgument, as SQLite's ABORT is).
  void InstallFailingTrigger(const Archive& archive) {
    if (archive.kind() == ArchiveKind::kSqlite) {
      testing::ExecOrFail(archive.raw_handle(),
                          "CREATE TRIGGER fail_on_boom BEFORE INSERT ON labels WHEN NEW.key = "
                          "'boom' BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
      return;
    }
    store_.Sql(
        "CREATE FUNCTION public.fail_on_boom() RETURNS trigger LANGUAGE plpgsql AS $$ BEGIN IF "
        "NEW.key = 'boom' THEN RAISE EXCEPTION 'injected failure' USING ERRCODE = "
        "'check_violation'; END IF; RETURN NEW; END $$");
    store_.Sql(
        "CREATE TRIGGER fail_on_boom BEFORE INSERT ON mocapdb.labels FOR EACH ROW EXECUTE "
        "FUNCTION public.fail_on_boom()");
  }
  // A second handle on the same archive.
  Archive OpenAgain() {
    Result<Archive> archive = Archive::Open(store_.location(), OpenOptions());
    EXPECT_TRUE(archive.ok()) << archive.status().ToString();
    return std::move(archive).value();
  }
};

INSTANTIATE_TEST_SUITE_P(Backends, ArchiveTransactionTest, testing::BothBackends(),
                         testing::BackendName);

TEST_P(ArchiveTransactionTest, FailedInsertLeavesArchiveIdentical) {
  Archive archive = OpenNew();
  Motion kept = testing::MakeMotion("kept", 3);
  kept.labels = {{"content", "walk"}};
  ASSERT_THAT(archive.Put(kept, "h0"), IsOk());
  InstallFailingTrigger(archive);
  const std::string before = Dump(archive);
  ASSERT_NE(before.find("kept"), std::string::npos) << before;

  // A new skeleton too, so that a skeleton row is among what must be rolled back.
  Motion doomed = testing::MakeMotion("doomed", 4, 3.0f, /*chest_height=*/20.0);
  doomed.labels = {{"a", "1"}, {"boom", "x"}, {"z", "2"}};
  EXPECT_THAT(archive.Put(doomed, "h1"),
              StatusIs(StatusCode::kInvalidArgument, ": put doomed: injected failure"));
  EXPECT_EQ(Dump(archive), before);
  EXPECT_EQ(archive.motion_count(), 1);
  // The handle is usable afterwards (no transaction left open).
  doomed.labels.erase("boom");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(doomed, "h1"));
  EXPECT_EQ(put.kind, PutKind::kInserted);
}

TEST_P(ArchiveTransactionTest, FailedUpdateLeavesArchiveIdentical) {
  Archive archive = OpenNew();
  Motion original = testing::MakeMotion("walk", 3);
  original.labels = {{"content", "walk"}, {"style", "normal"}};
  ASSERT_THAT(archive.Put(original, "v1"), IsOk());
  InstallFailingTrigger(archive);
  const std::string before = Dump(archive);

  Motion changed = testing::MakeMotion("walk", 8, 7.0f, /*chest_height=*/30.0);
  changed.labels = {{"boom", "x"}};
  EXPECT_THAT(archive.Put(changed, "v2"),
              StatusIs(StatusCode::kInvalidArgument, "injected failure"));
  EXPECT_EQ(Dump(archive), before);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(1));
  EXPECT_EQ(loaded.positions, original.positions);
  EXPECT_EQ(loaded.labels, original.labels);
}

TEST_P(ArchiveTransactionTest, FailedPutSeenFromAnotherHandleIsInvisible) {
  Archive writer = OpenNew();
  Archive reader = OpenAgain();
  InstallFailingTrigger(writer);
  Motion doomed = testing::MakeMotion("doomed", 2);
  doomed.labels = {{"boom", "x"}};
  EXPECT_THAT(writer.Put(doomed, "h"), StatusIs(StatusCode::kInvalidArgument, "injected"));
  EXPECT_EQ(reader.motion_count(), 0);
  EXPECT_EQ(Count(reader, "motions"), 0);
  EXPECT_EQ(Count(reader, "skeletons"), 0);
  EXPECT_EQ(Count(reader, "frames"), 0);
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

TEST_P(ArchiveTransactionTest, ConcurrentReaderSeesNoneOrAllOfEachPut) {
  const std::string path = store_.location();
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
