// End-to-end tests of `mocapdb sql` and of the loadable extension in the stock sqlite3 shell, on
// the demo archive: the same question asked through `mocapdb query`, `mocapdb sql` and the
// shell gives the same motions and scores; the output formats; the read-only default refuses
// writes and leaves the file as it was; a --write script is all or nothing; SQL errors exit 3
// with SQLite's message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/testing/run_command.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::ReadWholeFile;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
using ::testing::HasSubstr;

using mocapdb::testing::kMocapdb;

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

// The sqlite3 shell with the extension loaded (and, in sanitizer builds, the sanitizer runtimes
// preloaded so that it can load an instrumented library).
std::string Shell(const std::string& db, const std::string& sql, const std::string& mode = "") {
  std::string env;
  if (std::string(MOCAPDB_SANITIZER_PRELOAD).size() > 1) {
    env = "LD_PRELOAD=" + Q(MOCAPDB_SANITIZER_PRELOAD) + " ASAN_OPTIONS=detect_leaks=0 ";
  }
  std::string extension = MOCAPDB_EXTENSION_PATH;
  extension = extension.substr(0, extension.size() - 3);  // ".so" is added by SQLite
  return env + Q(MOCAPDB_SQLITE3_SHELL) + " -bail " + mode + " " + Q(db) + " -cmd " +
         Q(".load " + extension) + " " + Q(sql);
}

class SqlCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(std::string(MOCAPDB_SQLITE3_SHELL).empty())
        << "the sqlite3 shell is needed (scripts/install-deps.sh installs it)";
    bvh_ = dir_ / "bvh";
    db_ = dir_ / "demo.db";
    auto gen = RunCommand(kMocapdb + " demo-data " + Q(bvh_) + " --takes 2");
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    auto imp = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) +
                          " --labels '{dataset}_{content}_{style}_{take}' -q");
    ASSERT_EQ(imp.exit_code, 0) << imp.err;
  }
  TempDir dir_;
  std::string bvh_, db_;
};

TEST_F(SqlCommandTest, QuerySqlAndShellAgree) {
  auto query = RunCommand(kMocapdb + " query " + Q(db_) +
                          " --id 3 --measure dtw -k 5 --where \"style = 'fast'\" --json");
  ASSERT_EQ(query.exit_code, 0) << query.err;
  const nlohmann::json expected = nlohmann::json::parse(query.out)["results"];
  ASSERT_EQ(expected.size(), 5u);
  const std::string sql =
      "SELECT s.motion_id, m.name, s.score FROM similar(3, 'dtw', 5, 'whole', 20, "
      "'style = ''fast''') AS s JOIN motions m ON m.id = s.motion_id ORDER BY s.rank";
  auto ours = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql) + " --json");
  ASSERT_EQ(ours.exit_code, 0) << ours.err;
  const nlohmann::json rows = nlohmann::json::parse(ours.out);
  auto shell = RunCommand(Shell(db_, sql, "-json"));
  ASSERT_EQ(shell.exit_code, 0) << shell.err;
  const nlohmann::json shell_rows = nlohmann::json::parse(shell.out);
  ASSERT_EQ(rows.size(), 5u);
  ASSERT_EQ(shell_rows.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(rows[i]["motion_id"], expected[i]["motion_id"]);
    EXPECT_EQ(rows[i]["name"], expected[i]["name"]);
    EXPECT_DOUBLE_EQ(rows[i]["score"].get<double>(), expected[i]["score"].get<double>());
    EXPECT_EQ(shell_rows[i]["motion_id"], expected[i]["motion_id"]);
    // The shell prints 15 significant digits.
    EXPECT_NEAR(shell_rows[i]["score"].get<double>(), expected[i]["score"].get<double>(),
                1e-12 * std::abs(expected[i]["score"].get<double>()));
  }
  // The scalar functions in the shell too.
  auto scalar = RunCommand(Shell(db_,
                                 "SELECT label(1, 'content'), labels(1), "
                                 "similarity(1, 1) > similarity(1, 20);"));
  ASSERT_EQ(scalar.exit_code, 0) << scalar.err;
  EXPECT_EQ(scalar.out,
            "punch|{\"content\":\"punch\",\"dataset\":\"demo\",\"style\":\"big\","
            "\"take\":\"001\"}|1\n");
}

TEST_F(SqlCommandTest, OutputFormats) {
  const std::string sql =
      "SELECT id, name, frame_rate_hz, NULL AS empty, 'a,\"b\"' AS quoted FROM motions "
      "WHERE id <= 2 ORDER BY id";
  auto table = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql));
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_THAT(table.out, HasSubstr("id  name"));
  EXPECT_THAT(table.out, HasSubstr("demo_punch_big_001"));
  EXPECT_THAT(table.out, HasSubstr("NULL"));
  EXPECT_THAT(table.out, HasSubstr("2 rows\n"));
  auto csv = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql) + " --csv");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(csv.out,
            "id,name,frame_rate_hz,empty,quoted\r\n"
            "1,demo_punch_big_001,30,,\"a,\"\"b\"\"\"\r\n"
            "2,demo_punch_big_002,30,,\"a,\"\"b\"\"\"\r\n");
  auto json = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql) + " --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json rows = nlohmann::json::parse(json.out);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["id"], 1);
  EXPECT_EQ(rows[0]["frame_rate_hz"], 30.0);
  EXPECT_TRUE(rows[0]["empty"].is_null());
  EXPECT_EQ(rows[1]["quoted"], "a,\"b\"");
  // -o writes the file instead.
  const std::string out = dir_ / "rows.csv";
  auto to_file = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql) + " --csv -o " + Q(out));
  ASSERT_EQ(to_file.exit_code, 0) << to_file.err;
  EXPECT_EQ(ReadWholeFile(out), csv.out);
}

TEST_F(SqlCommandTest, ReadOnlyByDefaultAndWriteIsAllOrNothing) {
  const std::string before = ReadWholeFile(db_);
  for (const char* sql : {"DELETE FROM motions", "UPDATE labels SET value = 'x'",
                          "CREATE TABLE t(x)", "PRAGMA user_version = 99"}) {
    SCOPED_TRACE(sql);
    auto r = RunCommand(kMocapdb + " sql " + Q(db_) + " " + Q(sql));
    EXPECT_EQ(r.exit_code, 3);
    EXPECT_THAT(r.err, HasSubstr("pass --write to change it"));
  }
  EXPECT_EQ(ReadWholeFile(db_), before);
  // A script failing in its second statement changes nothing.
  auto failed = RunCommand(kMocapdb + " sql " + Q(db_) + " --write " +
                           Q("UPDATE labels SET value = 'tired' WHERE key = 'style'; "
                             "SELECT * FROM no_such_table"));
  EXPECT_EQ(failed.exit_code, 3);
  EXPECT_THAT(failed.err, HasSubstr("statement 2: no such table: no_such_table"));
  EXPECT_THAT(failed.err, HasSubstr("nothing was changed"));
  auto count = RunCommand(kMocapdb + " sql " + Q(db_) +
                          " \"SELECT count(*) AS n FROM labels WHERE value = 'tired'\" --json");
  ASSERT_EQ(count.exit_code, 0) << count.err;
  EXPECT_EQ(nlohmann::json::parse(count.out)[0]["n"], 0);
  // Transaction control inside a --write script is refused before anything runs.
  auto begin = RunCommand(kMocapdb + " sql " + Q(db_) + " --write " +
                          Q("BEGIN; UPDATE labels SET value = 'x'; COMMIT"));
  EXPECT_EQ(begin.exit_code, 3);
  EXPECT_THAT(begin.err, HasSubstr("runs as one transaction"));
  // With --write the change lands, and the search functions see it.
  auto write = RunCommand(kMocapdb + " sql " + Q(db_) + " --write --csv " +
                          Q("UPDATE labels SET value = 'tired' WHERE key = 'style' AND "
                            "value = 'fast'; SELECT count(*) AS n FROM similar(1, 'altk', 100, "
                            "'whole', 20, 'style = ''tired''')"));
  ASSERT_EQ(write.exit_code, 0) << write.err;
  EXPECT_THAT(write.err, HasSubstr("8 rows changed"));  // 4 contents x 2 takes
  // The similar() inside the script reads the last commit: not yet the update.
  EXPECT_EQ(write.out, "n\r\n0\r\n");
  auto after = RunCommand(kMocapdb + " sql " + Q(db_) +
                          " \"SELECT count(*) AS n FROM similar(1, 'altk', 100, 'whole', 20, "
                          "'style = ''tired''')\" --json");
  ASSERT_EQ(after.exit_code, 0) << after.err;
  EXPECT_EQ(nlohmann::json::parse(after.out)[0]["n"], 8);
}

TEST_F(SqlCommandTest, ErrorsAreClear) {
  auto syntax = RunCommand(kMocapdb + " sql " + Q(db_) + " 'SELEC 1'");
  EXPECT_EQ(syntax.exit_code, 3);
  EXPECT_THAT(syntax.err, HasSubstr("sql: statement 1: near \"SELEC\": syntax error"));
  auto missing = RunCommand(kMocapdb + " sql " + Q(dir_ / "nope.db") + " 'SELECT 1'");
  EXPECT_EQ(missing.exit_code, 4);
  EXPECT_THAT(missing.err, HasSubstr("no such archive"));
  auto bad_arg = RunCommand(kMocapdb + " sql " + Q(db_) + " 'SELECT similarity(1, NULL)'");
  EXPECT_EQ(bad_arg.exit_code, 3);
  EXPECT_THAT(bad_arg.err, HasSubstr("similarity(): argument 2 (a motion id): must be an integer"));
  auto both = RunCommand(kMocapdb + " sql " + Q(db_) + " 'SELECT 1' --csv --json");
  EXPECT_EQ(both.exit_code, 2);
  // The shell reports the same errors.
  auto shell = RunCommand(Shell(db_, "SELECT * FROM similar(1) WHERE k > 2;"));
  EXPECT_NE(shell.exit_code, 0);
  EXPECT_THAT(shell.err, HasSubstr("the argument column 'k' takes '=' only"));
}

}  // namespace
}  // namespace mocapdb::cli
