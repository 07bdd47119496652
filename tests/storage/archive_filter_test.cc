// Tests for Archive::List / ListIds filters (storage/archive.h, internal/motion_filter.h):
// label and field columns, zero/one/all results, SQLite's error text, and refusal of anything
// but one read-only expression; the label values a filter offers and the motion count.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "storage/archive.h"
#include "storage/backend.h"
#include "storage/internal/motion_filter.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using testing::IsOk;
using testing::StatusIs;

class ArchiveFilterTest : public testing::BothBackendsTest {
 protected:
  void SetUp() override {
    BothBackendsTest::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    archive_ = std::make_unique<Archive>(OpenNew());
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

  bool sqlite() const { return GetParam() == ArchiveKind::kSqlite; }

  std::unique_ptr<Archive> archive_;
};
INSTANTIATE_TEST_SUITE_P(Backends, ArchiveFilterTest, testing::BothBackends(),
                         testing::BackendName);
// What each database refuses, in its own words: one backend each.
class SqliteFilterTest : public ArchiveFilterTest {};
INSTANTIATE_TEST_SUITE_P(Sqlite, SqliteFilterTest, ::testing::Values(ArchiveKind::kSqlite),
                         testing::BackendName);
class PostgresFilterTest : public ArchiveFilterTest {};
INSTANTIATE_TEST_SUITE_P(Postgres, PostgresFilterTest, ::testing::Values(ArchiveKind::kPostgres),
                         testing::BackendName);

TEST_P(ArchiveFilterTest, EmptyOrBlankMeansAll) {
  EXPECT_THAT(Ids(""), ElementsAre(1, 2, 3));
  EXPECT_THAT(Ids("  \n\t"), ElementsAre(1, 2, 3));
  // SQLite takes any non-zero number as true; PostgreSQL wants a boolean.
  EXPECT_THAT(Ids(sqlite() ? "1" : "true"), ElementsAre(1, 2, 3));
}

TEST_P(ArchiveFilterTest, LabelColumns) {
  EXPECT_THAT(Ids("content = 'walk'"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("content = 'run'"), ElementsAre(3));
  EXPECT_THAT(Ids("content = 'swim'"), IsEmpty());
  EXPECT_THAT(Ids("style IS NULL"), ElementsAre(3));
  EXPECT_THAT(Ids("style IN ('happy', 'normal') AND content <> 'run'"), ElementsAre(1, 2));
  // Column names are case-insensitive (PostgreSQL folds unquoted names to lower case).
  EXPECT_THAT(Ids("CONTENT = 'run'"), ElementsAre(3));
}

TEST_P(ArchiveFilterTest, FieldColumns) {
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

TEST_P(ArchiveFilterTest, LabelKeyCollidingWithAFieldIsPrefixed) {
  EXPECT_THAT(Ids("label_name = 'Alice'"), ElementsAre(1));
  EXPECT_THAT(Ids("name = 'Alice'"), IsEmpty());  // the field, not the label
}

TEST_P(ArchiveFilterTest, ReadOnlySubqueriesAndFunctionsAreAllowed) {
  EXPECT_THAT(Ids("id IN (SELECT motion_id FROM labels WHERE key = 'style')"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("length(name) = 10"), ElementsAre(2, 3));
  EXPECT_THAT(Ids("frames = (SELECT max(frames) FROM motion_fields)"), ElementsAre(3));
  EXPECT_THAT(Ids("id IN (WITH RECURSIVE n(x) AS (SELECT 1 UNION ALL SELECT x + 2 FROM n "
                  "WHERE x < 3) SELECT x FROM n)"),
              ElementsAre(1, 3));
  EXPECT_THAT(Ids("content = 'walk' -- a trailing comment"), ElementsAre(1, 2));
}

TEST_P(ArchiveFilterTest, SqlErrorsComeBackWithTheDatabasesText) {
  EXPECT_THAT(archive_->List("contnt = 'walk'"),
              StatusIs(StatusCode::kInvalidArgument,
                       sqlite() ? "--where: no such column: contnt"
                                : "--where: column \"contnt\" does not exist"));
  EXPECT_THAT(
      archive_->ListIds("content = "),
      StatusIs(StatusCode::kInvalidArgument, sqlite() ? "--where: near \")\": syntax error"
                                                      : "--where: syntax error at or near \")\""));
  EXPECT_THAT(archive_->List("nosuchfunction(1)"),
              StatusIs(StatusCode::kInvalidArgument,
                       sqlite() ? "--where: no such function: nosuchfunction"
                                : "--where: function nosuchfunction(integer) does not exist"));
}

TEST_P(PostgresFilterTest, WritesAndSecondStatementsAreRefused) {
  const std::string before = Dump(*archive_);
  EXPECT_THAT(archive_->List("1=1; DELETE FROM motions"),
              StatusIs(StatusCode::kInvalidArgument, "--where: syntax error at or near \";\""));
  EXPECT_THAT(archive_->List("1) ORDER BY id; DELETE FROM motions; SELECT (1"),
              StatusIs(StatusCode::kInvalidArgument, "--where: only one statement is allowed"));
  // A data-modifying WITH is refused by the parser inside an expression...
  EXPECT_THAT(archive_->List("id IN (WITH d AS (DELETE FROM mocapdb.motions RETURNING id) "
                             "SELECT id FROM d)"),
              StatusIs(StatusCode::kInvalidArgument,
                       "--where: WITH clause containing a data-modifying statement must be at "
                       "the top level"));
  // ... and whatever else writes, by the read-only transaction the filter runs in.
  EXPECT_THAT(archive_->List("setval('mocapdb.motions_id_seq', 100) > 0"),
              StatusIs(StatusCode::kInvalidArgument,
                       "--where: cannot execute setval() in a read-only transaction"));
  EXPECT_EQ(Dump(*archive_), before);
  // The session is not left read-only or restricted: writes work afterwards.
  ASSERT_THAT(archive_->SetLabel(3, "content", "jog"), IsOk());
  EXPECT_THAT(Ids("content = 'jog'"), ElementsAre(3));
}

TEST_P(SqliteFilterTest, WritesAndSecondStatementsAreRefused) {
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

TEST_P(ArchiveFilterTest, LabelsAddedLaterBecomeColumns) {
  EXPECT_THAT(
      archive_->List("take = '2'"),
      StatusIs(StatusCode::kInvalidArgument, sqlite() ? "--where: no such column: take"
                                                      : "--where: column \"take\" does not exist"));
  ASSERT_THAT(archive_->SetLabel(2, "take", "2"), IsOk());
  EXPECT_THAT(Ids("take = '2'"), ElementsAre(2));
  EXPECT_THAT(Ids("take IS NULL"), ElementsAre(1, 3));
}

TEST(LabelColumnNamesTest, CollisionsGetPrefixAndSuffix) {
  using storage::LabelColumnNames;
  EXPECT_THAT(LabelColumnNames({"content", "style"}), ElementsAre("content", "style"));
  EXPECT_THAT(LabelColumnNames({"ID", "content", "name"}),
              ElementsAre("label_ID", "content", "label_name"));
  EXPECT_THAT(LabelColumnNames({"Style", "label_name", "name", "style"}),
              ElementsAre("Style", "label_name", "label_name_2", "label_style"));
  EXPECT_THAT(LabelColumnNames({}), IsEmpty());
}

TEST_P(ArchiveFilterTest, OddKeysAreQuotedNotInjected) {
  Archive& archive = *archive_;
  Motion motion = testing::MakeMotion("a", 1);
  motion.labels = {{"it's \"odd\"", "yes"}, {"two words", "x'y"}};
  ASSERT_THAT(archive.Put(motion, "h"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> ids,
                               archive.ListIds("\"it's \"\"odd\"\"\" = 'yes' AND "
                                               "\"two words\" = 'x''y'"));
  EXPECT_THAT(ids, ElementsAre(4));
}

TEST_P(ArchiveFilterTest, LabelValuesAndCount) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto values, archive_->LabelValues());
  EXPECT_EQ(values.size(), 3u);
  EXPECT_THAT(values["content"], ElementsAre("run", "walk"));  // distinct, sorted
  EXPECT_THAT(values["style"], ElementsAre("happy", "normal"));
  EXPECT_THAT(values["name"], ElementsAre("Alice"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, archive_->MotionCount());
  EXPECT_EQ(count, 3);
  OpenOptions create;
  create.create_if_missing = true;
  testing::TestArchive other(GetParam());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive empty, Archive::Open(other.location(), create));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto none, empty.LabelValues());
  EXPECT_TRUE(none.empty());
  EXPECT_THAT(empty.MotionCount(), IsOk());
  EXPECT_EQ(*empty.MotionCount(), 0);
}

}  // namespace
}  // namespace mocapdb
