// The PostgreSQL extension (sql/postgres/) in a real server, the tests' own cluster: the 174
// Bandai clips imported by `mocapdb import` into a PostgreSQL database and into a SQLite file;
// similar() in psql's SQL gives the same ranks and scores as the SQLite similar() on the same
// clips, similarity() equals the score similar() ranks by, label() and labels() read the labels,
// similar() joins users' own tables, bad arguments are PostgreSQL errors with clear messages,
// and statement_timeout ends a long query with PostgreSQL's own error, the session usable after.
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"

namespace mocapdb {
namespace {

using testing::kBandai;
using testing::kMocapdb;
using testing::RunCommand;
using testing::TestArchive;

std::string Q(const std::string& s) { return testing::ShellQuote(s); }

// One connection to the test database; Rows returns every row as text (NULL as "NULL").
class Session {
 public:
  explicit Session(const std::string& conninfo) : conn_(PQconnectdb(conninfo.c_str())) {
    EXPECT_EQ(PQstatus(conn_), CONNECTION_OK) << PQerrorMessage(conn_);
    PQsetNoticeProcessor(
        conn_, [](void*, const char*) {}, nullptr);
  }
  ~Session() { PQfinish(conn_); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // The rows of `sql`, or the error message as error().
  std::vector<std::vector<std::string>> Rows(const std::string& sql) {
    error_.clear();
    std::vector<std::vector<std::string>> rows;
    PGresult* r = PQexec(conn_, sql.c_str());
    const ExecStatusType status = PQresultStatus(r);
    if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) {
      const char* primary = PQresultErrorField(r, PG_DIAG_MESSAGE_PRIMARY);
      const char* state = PQresultErrorField(r, PG_DIAG_SQLSTATE);
      error_ = primary != nullptr ? primary : PQerrorMessage(conn_);
      sqlstate_ = state != nullptr ? state : "";
    }
    for (int i = 0; i < PQntuples(r); ++i) {
      std::vector<std::string> row;
      for (int c = 0; c < PQnfields(r); ++c) {
        row.push_back(PQgetisnull(r, i, c) ? "NULL" : PQgetvalue(r, i, c));
      }
      rows.push_back(std::move(row));
    }
    PQclear(r);
    return rows;
  }
  const std::string& error() const { return error_; }
  const std::string& sqlstate() const { return sqlstate_; }

 private:
  PGconn* conn_;
  std::string error_;
  std::string sqlstate_;
};

class PostgresExtensionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (TestArchive(ArchiveKind::kPostgres).ready() && std::filesystem::exists(kBandai)) {
      postgres_ = new TestArchive(ArchiveKind::kPostgres);
      sqlite_ = new TestArchive(ArchiveKind::kSqlite);
      for (const TestArchive* store : {postgres_, sqlite_}) {
        const auto imported =
            RunCommand(kMocapdb + " import " + Q(store->location()) + " " + Q(kBandai) +
                       " --labels '{dataset}_{content}_{style}_{take}' -q");
        EXPECT_EQ(imported.exit_code, 0) << imported.err;
      }
    }
  }
  static void TearDownTestSuite() {
    delete postgres_;
    delete sqlite_;
    postgres_ = sqlite_ = nullptr;
  }
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    TestArchive probe(ArchiveKind::kPostgres);
    MOCAPDB_REQUIRE_TEST_ARCHIVE(probe);
    ASSERT_NE(postgres_, nullptr);
    session_ = std::make_unique<Session>(postgres_->location());
    session_->Rows("CREATE EXTENSION IF NOT EXISTS mocapdb");
    ASSERT_EQ(session_->error(), "") << "is the extension installed? (ctest fixture postgres)";
  }

  // The SQLite similar() of the same query, as rows of text like Session::Rows.
  static std::vector<std::vector<std::string>> SqliteSimilar(const std::string& args) {
    const auto r = RunCommand(
        kMocapdb + " sql " + Q(sqlite_->location()) + " " +
        Q("SELECT rank, motion_id, name, score, raw_score FROM similar(" + args + ")") + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::vector<std::vector<std::string>> rows;
    for (const auto& row : nlohmann::json::parse(r.out)) {
      rows.push_back({std::to_string(row["rank"].get<int>()),
                      std::to_string(row["motion_id"].get<int64_t>()),
                      row["name"].get<std::string>(), Number(row["score"].get<double>()),
                      Number(row["raw_score"].get<double>())});
    }
    return rows;
  }
  static std::string Number(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.12g", v);
    return buf;
  }

  static TestArchive* postgres_;
  static TestArchive* sqlite_;
  std::unique_ptr<Session> session_;
};

TestArchive* PostgresExtensionTest::postgres_ = nullptr;
TestArchive* PostgresExtensionTest::sqlite_ = nullptr;

TEST_F(PostgresExtensionTest, SimilarEqualsTheSqliteSimilarOnTheSameClips) {
  // (SQLite arguments, PostgreSQL arguments): the same query.
  const std::vector<std::pair<std::string, std::string>> queries = {
      {"1, 'altk', 10", "1, 'altk', 10"},
      {"25, 'dtw', 7", "25, 'dtw', 7"},
      {"100, 'amss', 5", "100, 'amss', 5"},
      {"1, 'altk', 10, 'whole', 1, 'content = ''walk'''",
       "1, 'altk', 10, filter => 'content = ''walk'''"},
      {"40, 'dtw', 5, 'whole', 1, '', 0, 1", "40, 'dtw', 5, exact => true"},
  };
  for (const auto& [args, pg_args] : queries) {
    SCOPED_TRACE(args);
    std::vector<std::vector<std::string>> rows = session_->Rows(
        "SELECT rank, motion_id, name, score, raw_score FROM similar(" + pg_args + ")");
    ASSERT_EQ(session_->error(), "");
    for (auto& row : rows) {
      row[3] = Number(std::stod(row[3]));
      row[4] = Number(std::stod(row[4]));
    }
    const std::vector<std::vector<std::string>> expected = SqliteSimilar(args);
    ASSERT_FALSE(expected.empty());
    EXPECT_EQ(rows, expected);
  }
  // By name too, and the counts of the query on every row.
  const auto by_name = session_->Rows(
      "SELECT motion_id, passed_filter, scored FROM similar((SELECT name FROM mocapdb.motions "
      "WHERE id = 1), k => 3)");
  ASSERT_EQ(by_name.size(), 3u) << session_->error();
  EXPECT_EQ(by_name[0][1], "173");
}

TEST_F(PostgresExtensionTest, SimilarityLabelsAndJoinsWithUsersTables) {
  const auto top = session_->Rows("SELECT motion_id, score FROM similar(1, 'dtw', 1)");
  ASSERT_EQ(top.size(), 1u) << session_->error();
  const auto pair =
      session_->Rows("SELECT similarity(1, " + top[0][0] + ", 'dtw') = " + top[0][1] + "::float8");
  ASSERT_EQ(pair.size(), 1u) << session_->error();
  EXPECT_EQ(pair[0][0], "t");
  const auto label = session_->Rows("SELECT label(1, 'dataset'), labels(1)->>'content'");
  ASSERT_EQ(label.size(), 1u) << session_->error();
  EXPECT_EQ(label[0][0], "dataset-1");
  EXPECT_NE(label[0][1], "NULL");
  session_->Rows(
      "CREATE TABLE IF NOT EXISTS takes (motion_id bigint, reviewer text); "
      "TRUNCATE takes; INSERT INTO takes SELECT id, 'alice' FROM mocapdb.motions");
  const auto joined = session_->Rows(
      "SELECT s.rank, t.reviewer FROM similar(1, k => 4) AS s JOIN takes AS t ON t.motion_id = "
      "s.motion_id ORDER BY s.rank");
  ASSERT_EQ(joined.size(), 4u) << session_->error();
  EXPECT_EQ(joined[3][0], "4");
  EXPECT_EQ(joined[3][1], "alice");
}

TEST_F(PostgresExtensionTest, BadArgumentsArePostgresErrorsNamingThem) {
  session_->Rows("SELECT * FROM similar(1, 'nope')");
  EXPECT_EQ(session_->error(),
            "mocapdb: similar(): measure: unknown measure 'nope'; choose altk, dtw or amss");
  EXPECT_EQ(session_->sqlstate(), "22023");
  session_->Rows("SELECT * FROM similar(1, k => 0)");
  EXPECT_EQ(session_->error(), "mocapdb: similar(): k: must be between 1 and 1000000, got 0");
  session_->Rows("SELECT * FROM similar('no such clip')");
  EXPECT_EQ(session_->error(), "mocapdb: mocapdb: no motion with id or name \"no such clip\"");
  session_->Rows("SELECT * FROM similar(1, filter => 'contnt = 1')");
  EXPECT_EQ(session_->error(), "column \"contnt\" does not exist");
  session_->Rows("SELECT similarity(1, 99999)");
  EXPECT_NE(session_->error().find("no motion 99999"), std::string::npos) << session_->error();
  // The session goes on after each error.
  EXPECT_EQ(session_->Rows("SELECT count(*) FROM similar(2, k => 2)").at(0).at(0), "2");
}

TEST_F(PostgresExtensionTest, StatementTimeoutEndsALongQueryAndTheSessionGoesOn) {
  session_->Rows("SET statement_timeout = 100");
  session_->Rows("SELECT count(*) FROM similar(5, 'amss', 10, 'window', 1, exact => true)");
  EXPECT_EQ(session_->error(), "canceling statement due to statement timeout");
  EXPECT_EQ(session_->sqlstate(), "57014");
  session_->Rows("SET statement_timeout = 0");
  EXPECT_EQ(session_->Rows("SELECT count(*) FROM similar(5, k => 3)").at(0).at(0), "3");
}

}  // namespace
}  // namespace mocapdb
