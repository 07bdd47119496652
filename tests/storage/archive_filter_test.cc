// Tests for Archive::List / ListIds filters (storage/archive.h, internal/motion_filter.h):
// label and field columns, zero/one/all results, SQLite's error text, and refusal of anything
// but one read-only expression; the label values a filter offers and the motion count.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "storage/archive.h"
#include "storage/internal/motion_filter.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using testing::IsOk;
using testing::StatusIs;

class ArchiveFilterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    OpenOptions options;
    options.create_if_missing = true;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir_ / "a.mocapdb", options));
    archive_ = std::make_unique<Archive>(std::move(archive));
    Motion walk = testing::MakeMotion("walk_normal", 10);
    walk.labels = {{"content", "walk"}, {"style", "normal"}, {"name", "Alice"}};
    Motion walk_happy = testing::MakeMotion("walk_happy", 120);
    walk_happy.labels = {{"content", "walk"}, {"style", "happy"}};
    Motion run = testing::MakeMotion("run_normal", 200);
    run.frame_rate_hz = 60;
    run.labels = {{"content", "run"}};
    ASSERT_THAT(archive_->Put(walk, "h1"), IsOk());
    ASSERT_THAT(archive_->Put(walk_happy, "h2"), IsOk());
    ASSERT_THAT(archive_->Put(run, "h3"), IsOk());
  }

  std::vector<int64_t> Ids(std::string_view where) {
    Result<std::vector<MotionInfo>> infos = archive_->List(where);
    EXPECT_THAT(infos, IsOk()) << where;
    std::vector<int64_t> ids;
    if (!infos.ok()) return ids;
    for (const MotionInfo& info : *infos) ids.push_back(info.id);
    Result<std::vector<int64_t>> only_ids = archive_->ListIds(where);
    EXPECT_THAT(only_ids, IsOk());
    if (only_ids.ok()) {
      EXPECT_EQ(*only_ids, ids) << where;
    }
    return ids;
  }

  testing::ScratchDir dir_;
  std::unique_ptr<Archive> archive_;
};

TEST_F(ArchiveFilterTest, EmptyOrBlankMeansAll) {
  EXPECT_THAT(Ids(""), ElementsAre(1, 2, 3));
  EXPECT_THAT(Ids("  \n\t"), ElementsAre(1, 2, 3));
  EXPECT_THAT(Ids("1"), ElementsAre(1, 2, 3));
}

TEST_F(ArchiveFilterTest, LabelColumns) {
  EXPECT_THAT(Ids("content = 'walk'"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("content = 'run'"), ElementsAre(3));
  EXPECT_THAT(Ids("content = 'swim'"), IsEmpty());
  EXPECT_THAT(Ids("style IS NULL"), ElementsAre(3));
  EXPECT_THAT(Ids("style IN ('happy', 'normal') AND content <> 'run'"), ElementsAre(1, 2));
  // Column names are case-insensitive, as always in SQLite.
  EXPECT_THAT(Ids("CONTENT = 'run'"), ElementsAre(3));
}

TEST_F(ArchiveFilterTest, FieldColumns) {
  EXPECT_THAT(Ids("content = 'walk' AND frames > 100"), ElementsAre(2));
  EXPECT_THAT(Ids("fps = 60"), ElementsAre(3));
  EXPECT_THAT(Ids("duration > 3.9"), ElementsAre(2));  // 120 / 30 = 4 s; 200 / 60 = 3.33 s
  EXPECT_THAT(Ids("duration > 3"), ElementsAre(2, 3));
  EXPECT_THAT(Ids("joints = 3 AND format = 'bvh'"), ElementsAre(1, 2, 3));
  EXPECT_THAT(Ids("name LIKE 'walk%'"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("source = '/captures/run_normal.bvh'"), ElementsAre(3));
  EXPECT_THAT(Ids("id >= 2"), ElementsAre(2, 3));
  EXPECT_THAT(Ids("imported_at LIKE '20%Z'"), ElementsAre(1, 2, 3));
}

TEST_F(ArchiveFilterTest, LabelKeyCollidingWithAFieldIsPrefixed) {
  EXPECT_THAT(Ids("label_name = 'Alice'"), ElementsAre(1));
  EXPECT_THAT(Ids("name = 'Alice'"), IsEmpty());  // the field, not the label
}

TEST_F(ArchiveFilterTest, ReadOnlySubqueriesAndFunctionsAreAllowed) {
  EXPECT_THAT(Ids("id IN (SELECT motion_id FROM labels WHERE key = 'style')"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("length(name) = 10"), ElementsAre(2, 3));
  EXPECT_THAT(Ids("frames = (SELECT max(frames) FROM motion_fields)"), ElementsAre(3));
  EXPECT_THAT(Ids("id IN (WITH RECURSIVE n(x) AS (SELECT 1 UNION ALL SELECT x + 2 FROM n "
                  "WHERE x < 3) SELECT x FROM n)"),
              ElementsAre(1, 3));
  EXPECT_THAT(Ids("content = 'walk' -- a trailing comment"), ElementsAre(1, 2));
}

TEST_F(ArchiveFilterTest, SqlErrorsComeBackWithSqliteText) {
  EXPECT_THAT(archive_->List("contnt = 'walk'"),
              StatusIs(StatusCode::kInvalidArgument, "--where: no such column: contnt"));
  EXPECT_THAT(archive_->ListIds("content = "),
              StatusIs(StatusCode::kInvalidArgument, "--where: near \")\": syntax error"));
  EXPECT_THAT(archive_->List("nosuchfunction(1)"),
              StatusIs(StatusCode::kInvalidArgument, "--where: no such function: nosuchfunction"));
}

TEST_F(ArchiveFilterTest, WritesAndSecondStatementsAreRefused) {
  const std::string before = testing::DumpArchive(archive_->raw_handle());
  // Inside the parentheses the ';' is a syntax error.
  EXPECT_THAT(archive_->List("1=1; DELETE FROM motions"),
              StatusIs(StatusCode::kInvalidArgument, "--where: near \";\": syntax error"));
  // Closing the parentheses to end the statement early leaves a tail: refused, never run.
  EXPECT_THAT(archive_->List("1) ORDER BY id; DELETE FROM motions; SELECT (1"),
              StatusIs(StatusCode::kInvalidArgument, "--where: only one statement is allowed"));
  EXPECT_THAT(archive_->ListIds("1);"),
              StatusIs(StatusCode::kInvalidArgument, "--where: only one statement is allowed"));
  // A DELETE cannot be a subquery; SQLite does not even parse it.
  EXPECT_THAT(archive_->List("(SELECT 1 FROM (DELETE FROM motions RETURNING id))"),
              StatusIs(StatusCode::kInvalidArgument, "--where: near \"DELETE\": syntax error"));
  // What parses but is not a read is stopped by the authorizer.
  EXPECT_THAT(archive_->List("1 = (SELECT count(*) FROM pragma_table_info('motions'))"),
              StatusIs(StatusCode::kInvalidArgument, "--where: not authorized"));
  EXPECT_THAT(archive_->List("load_extension('x') IS NULL"),
              StatusIs(StatusCode::kInvalidArgument, "--where: not authorized"));
  EXPECT_THAT(archive_->List("1) ORDER BY id; ATTACH 'x.db' AS x; SELECT (1"),
              StatusIs(StatusCode::kInvalidArgument, "--where: only one statement is allowed"));
  EXPECT_EQ(testing::DumpArchive(archive_->raw_handle()), before);
  EXPECT_FALSE(std::filesystem::exists("x.db"));
  // The authorizer is removed afterwards: the raw handle writes as before.
  testing::ExecOrFail(archive_->raw_handle(),
                      "UPDATE labels SET value = 'jog' WHERE value = 'run'");
  EXPECT_THAT(Ids("content = 'jog'"), ElementsAre(3));
}

TEST_F(ArchiveFilterTest, LabelsAddedLaterBecomeColumns) {
  EXPECT_THAT(archive_->List("take = '2'"),
              StatusIs(StatusCode::kInvalidArgument, "--where: no such column: take"));
  ASSERT_THAT(archive_->SetLabel(2, "take", "2"), IsOk());
  EXPECT_THAT(Ids("take = '2'"), ElementsAre(2));
  EXPECT_THAT(Ids("take IS NULL"), ElementsAre(1, 3));
}

TEST(LabelColumnNamesTest, CollisionsGetPrefixAndSuffix) {
  using storage::internal::LabelColumnNames;
  EXPECT_THAT(LabelColumnNames({"content", "style"}), ElementsAre("content", "style"));
  EXPECT_THAT(LabelColumnNames({"ID", "content", "name"}),
              ElementsAre("label_ID", "content", "label_name"));
  EXPECT_THAT(LabelColumnNames({"Style", "label_name", "name", "style"}),
              ElementsAre("Style", "label_name", "label_name_2", "label_style"));
  EXPECT_THAT(LabelColumnNames({}), IsEmpty());
}

TEST(LabelColumnNamesTest, OddKeysAreQuotedNotInjected) {
  testing::ScratchDir dir;
  OpenOptions options;
  options.create_if_missing = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", options));
  Motion motion = testing::MakeMotion("a", 1);
  motion.labels = {{"it's \"odd\"", "yes"}, {"two words", "x'y"}};
  ASSERT_THAT(archive.Put(motion, "h"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> ids,
                               archive.ListIds("\"it's \"\"odd\"\"\" = 'yes' AND "
                                               "\"two words\" = 'x''y'"));
  EXPECT_THAT(ids, ElementsAre(1));
}

TEST_F(ArchiveFilterTest, LabelValuesAndCount) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto values, archive_->LabelValues());
  EXPECT_EQ(values.size(), 3u);
  EXPECT_THAT(values["content"], ElementsAre("run", "walk"));  // distinct, sorted
  EXPECT_THAT(values["style"], ElementsAre("happy", "normal"));
  EXPECT_THAT(values["name"], ElementsAre("Alice"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, archive_->MotionCount());
  EXPECT_EQ(count, 3);
  OpenOptions create;
  create.create_if_missing = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive empty, Archive::Open(dir_ / "empty.mocapdb", create));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto none, empty.LabelValues());
  EXPECT_TRUE(none.empty());
  EXPECT_THAT(empty.MotionCount(), IsOk());
  EXPECT_EQ(*empty.MotionCount(), 0);
}

}  // namespace
}  // namespace mocapdb
