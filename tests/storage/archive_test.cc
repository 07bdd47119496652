// Tests for storage/archive.h: Put/Load round trips, deduplication, updates in place, skeleton
// sharing, Remove, SetLabel, Resolve and read-only handles, on small hand-built motions.
#include "storage/archive.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using testing::IsOk;
using ::testing::MatchesRegex;
using testing::StatusIs;

class ArchiveTest : public testing::BothBackendsTest {};
INSTANTIATE_TEST_SUITE_P(Backends, ArchiveTest, testing::BothBackends(), testing::BackendName);

Archive OpenNew(const std::filesystem::path& path) {
  OpenOptions options;
  options.create_if_missing = true;
  Result<Archive> archive = Archive::Open(path, options);
  EXPECT_THAT(archive, IsOk());
  return std::move(archive).value();
}

std::vector<int64_t> Ids(const std::vector<MotionInfo>& infos) {
  std::vector<int64_t> ids;
  for (const MotionInfo& info : infos) ids.push_back(info.id);
  return ids;
}

void ExpectSameSkeleton(const Skeleton& actual, const Skeleton& expected) {
  ASSERT_EQ(actual.joint_count(), expected.joint_count());
  for (int j = 0; j < expected.joint_count(); ++j) {
    const Joint& a = actual.joints[j];
    const Joint& e = expected.joints[j];
    EXPECT_EQ(a.name, e.name);
    EXPECT_EQ(a.parent, e.parent);
    EXPECT_EQ(a.offset, e.offset) << e.name;  // doubles exactly, via shortest round-trip text
    EXPECT_EQ(a.channels, e.channels) << e.name;
    EXPECT_EQ(a.end_site, e.end_site) << e.name;
  }
}

TEST_P(ArchiveTest, PutThenLoadRoundTripsEverything) {
  Archive archive = OpenNew();
  Motion motion = testing::MakeMotion("walk_01", 5, 2.5f);
  motion.labels = {{"content", "walk"}, {"style", "happy"}, {"note", "it's \"quoted\""}};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(motion, "hash-1"));
  EXPECT_EQ(put.kind, PutKind::kInserted);
  EXPECT_EQ(put.id, 1);
  EXPECT_EQ(put.note, "");

  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(put.id));
  EXPECT_EQ(loaded.name, "walk_01");
  EXPECT_EQ(loaded.source, "/captures/walk_01.bvh");
  EXPECT_EQ(loaded.format, "bvh");
  EXPECT_EQ(loaded.frame_rate_hz, 30);
  EXPECT_EQ(loaded.frame_count, 5);
  ExpectSameSkeleton(loaded.skeleton, motion.skeleton);
  EXPECT_EQ(loaded.positions, motion.positions);  // float in, float out: exact
  ASSERT_EQ(loaded.channels.size(), motion.channels.size());
  for (size_t i = 0; i < motion.channels.size(); ++i) {
    EXPECT_EQ(loaded.channels[i], static_cast<double>(static_cast<float>(motion.channels[i]))) << i;
  }
  // The narrowing is real: 2.5 + 1/3 is not a float.
  EXPECT_NE(loaded.channels[9], motion.channels[9]);
  EXPECT_EQ(loaded.labels, motion.labels);

  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive.Info(put.id));
  EXPECT_EQ(info.id, 1);
  EXPECT_EQ(info.name, "walk_01");
  EXPECT_EQ(info.content_hash, "hash-1");
  EXPECT_EQ(info.frame_count, 5);
  EXPECT_EQ(info.joint_count, 3);
  EXPECT_DOUBLE_EQ(info.duration_s, 5.0 / 30.0);
  EXPECT_EQ(info.skeleton_id, 1);
  EXPECT_THAT(info.imported_at,
              MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z"));
  EXPECT_EQ(info.labels, motion.labels);
  EXPECT_EQ(archive.motion_count(), 1);
}

TEST_P(ArchiveTest, ZeroFramesAndNoChannelsAreValid) {
  Archive archive = OpenNew();
  Motion motion = testing::MakeMotion("empty", 0);
  for (Joint& joint : motion.skeleton.joints) joint.channels.clear();
  motion.channels.clear();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(motion, "h"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(put.id));
  EXPECT_EQ(loaded.frame_count, 0);
  EXPECT_EQ(loaded.positions.rows(), 0);
  EXPECT_EQ(loaded.positions.cols(), 9);
  EXPECT_TRUE(loaded.channels.empty());
}

TEST_P(ArchiveTest, SameHashIsSkippedAndChangesNothing) {
  Archive archive = OpenNew();
  Motion first = testing::MakeMotion("walk_01", 4);
  first.labels = {{"content", "walk"}};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(first, "same"));
  const std::string before = Dump(archive);

  // Different name, source, frames and labels: only the hash counts.
  Motion second = testing::MakeMotion("copy_of_walk", 7, 9.0f);
  second.labels = {{"content", "run"}};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult again, archive.Put(second, "same"));
  EXPECT_EQ(again.kind, PutKind::kSkipped);
  EXPECT_EQ(again.id, put.id);
  EXPECT_EQ(again.note, "same content as motion 1 (walk_01)");
  EXPECT_EQ(Dump(archive), before);
}

TEST_P(ArchiveTest, SameSourceNewHashUpdatesInPlace) {
  Archive archive = OpenNew();
  Motion old_version = testing::MakeMotion("walk_01", 6, 1.0f);
  old_version.labels = {{"content", "walk"}, {"style", "normal"}};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult other, archive.Put(testing::MakeMotion("run", 2), "r"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult first, archive.Put(old_version, "v1"));
  ASSERT_EQ(first.id, 2);

  Motion new_version = testing::MakeMotion("walk_01_fixed", 3, 50.0f, /*chest_height=*/12.0);
  new_version.source = old_version.source;
  new_version.format = "bvh2";
  new_version.frame_rate_hz = 60;
  new_version.labels = {{"take", "2"}};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult second, archive.Put(new_version, "v2"));
  EXPECT_EQ(second.kind, PutKind::kUpdated);
  EXPECT_EQ(second.id, 2);
  EXPECT_EQ(archive.motion_count(), 2);

  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(2));
  EXPECT_EQ(loaded.name, "walk_01_fixed");
  EXPECT_EQ(loaded.format, "bvh2");
  EXPECT_EQ(loaded.frame_rate_hz, 60);
  EXPECT_EQ(loaded.frame_count, 3);
  EXPECT_EQ(loaded.positions, new_version.positions);
  ExpectSameSkeleton(loaded.skeleton, new_version.skeleton);
  EXPECT_EQ(loaded.labels, (Labels{{"take", "2"}}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive.Info(2));
  EXPECT_EQ(info.content_hash, "v2");
  EXPECT_DOUBLE_EQ(info.duration_s, 3.0 / 60.0);
  // The old skeleton was used by both motions before, so it stays; the new one is added.
  EXPECT_EQ(Count(archive, "skeletons"), 2);
  // The untouched motion is untouched.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo run, archive.Info(other.id));
  EXPECT_EQ(run.content_hash, "r");
  // Updating back to the shared skeleton leaves the other skeleton orphaned: it is deleted.
  Motion third = testing::MakeMotion("walk_01", 2);
  third.source = old_version.source;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult back, archive.Put(third, "v3"));
  EXPECT_EQ(back.kind, PutKind::kUpdated);
  EXPECT_EQ(Count(archive, "skeletons"), 1);
  // The old hash is free again: the v1 content can be stored anew, and is a new motion.
  Motion v1_again = old_version;
  v1_again.source = "/elsewhere/walk_01.bvh";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult reinserted, archive.Put(v1_again, "v1"));
  EXPECT_EQ(reinserted.kind, PutKind::kInserted);
  EXPECT_EQ(reinserted.id, 3);
}

TEST_P(ArchiveTest, EmptySourceNeverUpdates) {
  Archive archive = OpenNew();
  Motion a = testing::MakeMotion("a", 1);
  a.source.clear();
  Motion b = testing::MakeMotion("b", 1);
  b.source.clear();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put_a, archive.Put(a, "ha"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put_b, archive.Put(b, "hb"));
  EXPECT_EQ(put_b.kind, PutKind::kInserted);
  EXPECT_NE(put_a.id, put_b.id);
}

TEST_P(ArchiveTest, EqualSkeletonsShareOneRowUntilTheLastUserIsRemoved) {
  Archive archive = OpenNew();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult a, archive.Put(testing::MakeMotion("a", 3), "ha"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult b, archive.Put(testing::MakeMotion("b", 8, 4), "hb"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult c,
                               archive.Put(testing::MakeMotion("c", 2, 1, 11.0), "hc"));
  EXPECT_EQ(Count(archive, "skeletons"), 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info_a, archive.Info(a.id));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info_b, archive.Info(b.id));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info_c, archive.Info(c.id));
  EXPECT_EQ(info_a.skeleton_id, info_b.skeleton_id);
  EXPECT_NE(info_a.skeleton_id, info_c.skeleton_id);

  ASSERT_THAT(archive.Remove({a.id}), IsOk());
  EXPECT_EQ(Count(archive, "skeletons"), 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded_b, archive.Load(b.id));
  EXPECT_EQ(loaded_b.skeleton.joints[1].offset[1], 10.25);
  ASSERT_THAT(archive.Remove({b.id}), IsOk());
  EXPECT_EQ(Count(archive, "skeletons"), 1);
  ASSERT_THAT(archive.Remove({c.id}), IsOk());
  EXPECT_EQ(Count(archive, "skeletons"), 0);
  // Frames and labels went with their motions (ON DELETE CASCADE).
  EXPECT_EQ(Count(archive, "frames"), 0);
  EXPECT_EQ(Count(archive, "labels"), 0);
}

TEST_P(ArchiveTest, RemoveIsAllOrNothing) {
  Archive archive = OpenNew();
  Motion a = testing::MakeMotion("a", 2);
  a.labels = {{"content", "walk"}};
  ASSERT_THAT(archive.Put(a, "ha"), IsOk());
  ASSERT_THAT(archive.Put(testing::MakeMotion("b", 2), "hb"), IsOk());
  const std::string before = Dump(archive);
  EXPECT_THAT(archive.Remove({1, 99, 2}), StatusIs(StatusCode::kNotFound, "no motion 99"));
  EXPECT_EQ(Dump(archive), before);
  EXPECT_THAT(archive.Remove({}), IsOk());
  EXPECT_EQ(Dump(archive), before);
  // Duplicates count once.
  EXPECT_THAT(archive.Remove({2, 2, 1}), IsOk());
  EXPECT_EQ(archive.motion_count(), 0);
  // Ids are never reused.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult c, archive.Put(testing::MakeMotion("c", 2), "hc"));
  EXPECT_EQ(c.id, 3);
}

TEST_P(ArchiveTest, InfoAndLoadOfUnknownIdAreNotFound) {
  Archive archive = OpenNew();
  const std::string path = archive.path().string();
  EXPECT_THAT(archive.Info(99), StatusIs(StatusCode::kNotFound, path + ": no motion 99"));
  EXPECT_THAT(archive.Load(99), StatusIs(StatusCode::kNotFound, path + ": no motion 99"));
}

TEST_P(ArchiveTest, SetLabelUpserts) {
  Archive archive = OpenNew();
  Motion motion = testing::MakeMotion("a", 2);
  motion.labels = {{"content", "walk"}};
  ASSERT_THAT(archive.Put(motion, "ha"), IsOk());
  ASSERT_THAT(archive.SetLabel(1, "style", "proud"), IsOk());
  ASSERT_THAT(archive.SetLabel(1, "content", "run"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive.Info(1));
  EXPECT_EQ(info.labels, (Labels{{"content", "run"}, {"style", "proud"}}));
  EXPECT_THAT(archive.SetLabel(7, "style", "x"), StatusIs(StatusCode::kNotFound, "no motion 7"));
  EXPECT_THAT(archive.SetLabel(1, "", "x"),
              StatusIs(StatusCode::kInvalidArgument, "empty label key"));
}

TEST_P(ArchiveTest, ResolveTakesAnIdOrAnExactName) {
  Archive archive = OpenNew();
  ASSERT_THAT(archive.Put(testing::MakeMotion("walk", 2), "h1"), IsOk());  // id 1
  ASSERT_THAT(archive.Put(testing::MakeMotion("run", 2), "h2"), IsOk());   // id 2
  Motion twin = testing::MakeMotion("walk", 2);
  twin.source = "/other/walk.bvh";
  ASSERT_THAT(archive.Put(twin, "h3"), IsOk());                         // id 3
  ASSERT_THAT(archive.Put(testing::MakeMotion("7", 2), "h4"), IsOk());  // id 4, named "7"

  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo by_id, archive.Resolve("2"));
  EXPECT_EQ(by_id.name, "run");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo by_name, archive.Resolve("run"));
  EXPECT_EQ(by_name.id, 2);
  // No motion 7: the digits are then a name.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo digits_name, archive.Resolve("7"));
  EXPECT_EQ(digits_name.id, 4);
  EXPECT_THAT(archive.Resolve("walk"),
              StatusIs(StatusCode::kInvalidArgument, "name \"walk\" is ambiguous: motions 1, 3"));
  EXPECT_THAT(archive.Resolve("Run"),
              StatusIs(StatusCode::kNotFound, "no motion with id or name \"Run\""));
  EXPECT_THAT(archive.Resolve("99"),
              StatusIs(StatusCode::kNotFound, "no motion with id or name \"99\""));
  EXPECT_THAT(archive.Resolve(""), StatusIs(StatusCode::kNotFound, "no motion with id or name"));
}

TEST_P(ArchiveTest, ListOrdersByIdWithLabels) {
  Archive archive = OpenNew();
  Motion a = testing::MakeMotion("a", 2);
  a.labels = {{"content", "walk"}};
  ASSERT_THAT(archive.Put(a, "ha"), IsOk());
  ASSERT_THAT(archive.Put(testing::MakeMotion("b", 3), "hb"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> all, archive.List());
  EXPECT_THAT(Ids(all), ElementsAre(1, 2));
  EXPECT_EQ(all[0].labels, a.labels);
  EXPECT_TRUE(all[1].labels.empty());
  EXPECT_EQ(all[1].frame_count, 3);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> ids, archive.ListIds());
  EXPECT_THAT(ids, ElementsAre(1, 2));
}

TEST_P(ArchiveTest, InvalidMotionsAreRejectedBeforeWriting) {
  Archive archive = OpenNew();
  ASSERT_THAT(archive.Put(testing::MakeMotion("kept", 2), "h0"), IsOk());
  const std::string before = Dump(archive);

  Motion short_positions = testing::MakeMotion("bad", 5);
  short_positions.positions.conservativeResize(4, 9);
  EXPECT_THAT(archive.Put(short_positions, "h1"),
              StatusIs(StatusCode::kInvalidArgument, "bad: positions are 4 x 9, expected 5 x 9"));
  Motion short_channels = testing::MakeMotion("bad", 5);
  short_channels.channels.pop_back();
  EXPECT_THAT(
      archive.Put(short_channels, "h1"),
      StatusIs(StatusCode::kInvalidArgument, "bad: channels hold 44 values, expected 5 x 9 = 45"));
  EXPECT_THAT(archive.Put(testing::MakeMotion("bad", 5), ""),
              StatusIs(StatusCode::kInvalidArgument, "bad: empty content hash"));
  Motion no_rate = testing::MakeMotion("bad", 5);
  no_rate.frame_rate_hz = 0;
  EXPECT_THAT(archive.Put(no_rate, "h1"),
              StatusIs(StatusCode::kInvalidArgument, "bad: frame rate 0 Hz is not positive"));
  Motion loop = testing::MakeMotion("bad", 5);
  loop.skeleton.joints[1].parent = 2;
  EXPECT_THAT(archive.Put(loop, "h1"),
              StatusIs(StatusCode::kInvalidArgument,
                       "bad: joint Chest has parent 2, which does not precede it"));
  Motion nan_offset = testing::MakeMotion("bad", 5);
  nan_offset.skeleton.joints[2].offset[0] = std::nan("");
  EXPECT_THAT(
      archive.Put(nan_offset, "h1"),
      StatusIs(StatusCode::kInvalidArgument, "bad: joint Chest_End has a non-finite offset"));
  Motion empty_key = testing::MakeMotion("bad", 5);
  empty_key.labels = {{"", "x"}};
  EXPECT_THAT(archive.Put(empty_key, "h1"),
              StatusIs(StatusCode::kInvalidArgument, "bad: a label has an empty key"));
  EXPECT_EQ(Dump(archive), before);
}

TEST(ArchiveSqliteTest, CorruptBlobsAreReportedWithSizes) {
  testing::ScratchDir dir;
  Archive archive = OpenNew(dir / "a.mocapdb");
  ASSERT_THAT(archive.Put(testing::MakeMotion("a", 4), "ha"), IsOk());
  // 4 frames x 9 floats x 4 bytes = 144.
  testing::ExecOrFail(archive.raw_handle(), "UPDATE frames SET positions = zeroblob(140)");
  EXPECT_THAT(archive.Load(1), StatusIs(StatusCode::kCorruption,
                                        "motion 1: positions blob has 140 bytes, expected 144"));
  testing::ExecOrFail(archive.raw_handle(),
                      "UPDATE frames SET positions = zeroblob(144), channels = zeroblob(4)");
  EXPECT_THAT(archive.Load(1), StatusIs(StatusCode::kCorruption,
                                        "motion 1: channels blob has 4 bytes, expected 144"));
  testing::ExecOrFail(archive.raw_handle(), "UPDATE skeletons SET definition = '{\"joints\":7}'");
  EXPECT_THAT(archive.Load(1), StatusIs(StatusCode::kCorruption, "motion 1: skeleton: "));
}

TEST(ArchiveSqliteTest, ReadOnlyHandleRefusesWrites) {
  testing::ScratchDir dir;
  {
    Archive writer = OpenNew(dir / "a.mocapdb");
    ASSERT_THAT(writer.Put(testing::MakeMotion("a", 2), "ha"), IsOk());
  }
  OpenOptions options;
  options.read_only = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", options));
  const std::string before = testing::DumpArchive(archive.raw_handle());
  EXPECT_THAT(archive.Put(testing::MakeMotion("b", 2), "hb"),
              StatusIs(StatusCode::kNotSupported, "archive opened read-only"));
  EXPECT_THAT(archive.Remove({1}), StatusIs(StatusCode::kNotSupported, "archive opened read-only"));
  EXPECT_THAT(archive.SetLabel(1, "k", "v"),
              StatusIs(StatusCode::kNotSupported, "archive opened read-only"));
  // SQLite itself refuses writes through the raw handle too.
  EXPECT_NE(sqlite3_exec(archive.raw_handle(), "DELETE FROM motions", nullptr, nullptr, nullptr),
            SQLITE_OK);
  EXPECT_EQ(testing::DumpArchive(archive.raw_handle()), before);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(1));
  EXPECT_EQ(loaded.name, "a");
  EXPECT_EQ(archive.motion_count(), 1);
}

TEST(ArchiveSqliteTest, MovedArchiveKeepsWorking) {
  testing::ScratchDir dir;
  Archive first = OpenNew(dir / "a.mocapdb");
  ASSERT_THAT(first.Put(testing::MakeMotion("a", 2), "ha"), IsOk());
  Archive second = std::move(first);
  EXPECT_EQ(second.motion_count(), 1);
  EXPECT_EQ(second.path(), dir / "a.mocapdb");
  Archive third = OpenNew(dir / "b.mocapdb");
  third = std::move(second);
  EXPECT_EQ(third.motion_count(), 1);
}

}  // namespace
}  // namespace mocapdb
