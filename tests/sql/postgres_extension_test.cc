// The PostgreSQL extension (sql/postgres/) in a real server, the tests' own cluster: the 174
// Bandai clips imported by `mocapdb import` into a PostgreSQL database and into a SQLite file;
// similar() in psql's SQL gives the same ranks and scores as the SQLite similar() on the same
// clips, similarity() equals the score similar() ranks by, label() and labels() read the labels,
// suggested labels (schema v5) stay apart from them and reach the filter as the relation
// suggested_labels as in the CLI's --where, similar() joins users' own tables, bad arguments are
// PostgreSQL errors with clear messages, statement_timeout and a cancel from another session
// (pg_cancel_backend) end a long query promptly with PostgreSQL's own error, the session usable
// after, and the memory of each call comes back (the backend's resident size stops growing over
// hundreds of calls); similar(bytea) of a stored motion's prepared row equals similar(id).
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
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

// similar(bytea): the query as its prepared sequences (what a sharded archive sends each shard)
// gives exactly the rows of similar(id) for a stored motion's own row and id: ranks, ids,
// names, scores, segments and counts, for every measure, with a filter, partial queries of both
// modes, and with and without the coarse filter.
TEST_F(PostgresExtensionTest, SimilarOfAPreparedQueryEqualsSimilarOfTheStoredMotion) {
  const std::string columns =
      "rank, motion_id, name, score, raw_score, start_frame, end_frame, passed_filter, scored, "
      "skipped_short, coarse_filter";
  // (the motion, the arguments after the query)
  const std::vector<std::pair<int, std::string>> queries = {
      {1, "'altk', 10"},
      {25, "'dtw', 7"},
      {100, "'amss', 5"},
      {40, "'dtw', 5, exact => true"},
      {7, "'altk', 6, filter => 'style = ''sad'''"},
      {12, "'amss', 4, filter => 'content <> ''walk''', exact => true"},
      {30, "'dtw', 5, 'subsequence'"},
      {31, "'altk', 5, 'window', 8"},
      {32, "'amss', 3, 'subsequence', exact => true"},
  };
  // The current configuration's id and key.
  const std::string current =
      "(SELECT value::bigint FROM mocapdb.meta WHERE key = 'current_configuration')";
  const std::string key = "(SELECT key FROM mocapdb.configurations WHERE id = " + current + ")";
  for (const auto& [id, args] : queries) {
    SCOPED_TRACE(std::to_string(id) + ", " + args);
    const std::string sid = std::to_string(id);
    const auto by_id =
        session_->Rows("SELECT " + columns + " FROM similar(" + sid + "::bigint, " + args + ")");
    ASSERT_EQ(session_->error(), "");
    ASSERT_FALSE(by_id.empty());
    const std::string row = "(SELECT sequences FROM mocapdb.prepared WHERE motion_id = " + sid +
                            " AND configuration_id = " + current + ")";
    const auto by_bytes = session_->Rows("SELECT " + columns + " FROM similar(" + row + ", " + key +
                                         ", " + sid + ", " + args + ")");
    ASSERT_EQ(session_->error(), "");
    EXPECT_EQ(by_bytes, by_id);
  }
  // Without the motion left out, it is its own best match.
  const auto own = session_->Rows(
      "SELECT motion_id FROM similar((SELECT sequences FROM mocapdb.prepared WHERE motion_id = 3 "
      "AND configuration_id = " +
      current + "), " + key + ", NULL, 'dtw', 1)");
  ASSERT_EQ(own.size(), 1u) << session_->error();
  EXPECT_EQ(own[0][0], "3");
  // Another configuration's query, and bytes that are no prepared query: errors naming them.
  session_->Rows(
      "SELECT * FROM similar((SELECT sequences FROM mocapdb.prepared LIMIT 1), 'other')");
  EXPECT_NE(session_->error().find("the query was prepared with configuration 'other'"),
            std::string::npos)
      << session_->error();
  EXPECT_EQ(session_->sqlstate(), "22023");
  session_->Rows("SELECT * FROM similar('\\x0102'::bytea, " + key + ")");
  EXPECT_NE(session_->error().find("similar(): query: prepared blob"), std::string::npos)
      << session_->error();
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

TEST_F(PostgresExtensionTest, SuggestedLabelsAreApartFromLabelsAsInTheCliWhere) {
  // Suggestions as `mocapdb suggest --apply` stores them (schema v5), of a key no clip has given.
  session_->Rows(
      "INSERT INTO mocapdb.suggested_labels (motion_id, key, value, confidence, method, "
      "suggested_at) VALUES (2, 'mood', 'calm', 0.8, 'test', '2026-01-01T00:00:00Z'), "
      "(3, 'mood', 'tense', 0.6, 'test', '2026-01-01T00:00:00Z')");
  ASSERT_EQ(session_->error(), "");
  // label() and labels() read the given labels only.
  const auto label =
      session_->Rows("SELECT label(2, 'mood') IS NULL, (labels(2)->>'mood') IS NULL");
  ASSERT_EQ(label.size(), 1u) << session_->error();
  EXPECT_EQ(label[0], (std::vector<std::string>{"t", "t"}));
  // The filter offers the relation suggested_labels, and its ids are those of the CLI's --where.
  const std::string where = "id IN (SELECT motion_id FROM suggested_labels WHERE key = 'mood')";
  const auto found = session_->Rows(
      "SELECT motion_id FROM similar(1, k => 1000, filter => 'id IN (SELECT motion_id FROM "
      "suggested_labels WHERE key = ''mood'')') ORDER BY motion_id");
  EXPECT_EQ(session_->error(), "");
  EXPECT_EQ(found, (std::vector<std::vector<std::string>>{{"2"}, {"3"}}));
  const auto listed = RunCommand(kMocapdb + " list " + Q(postgres_->location()) + " --where " +
                                 Q(where) + " --json");
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  std::vector<std::vector<std::string>> cli_ids;
  for (const auto& m : nlohmann::json::parse(listed.out)) {
    cli_ids.push_back({std::to_string(m["id"].get<int64_t>())});
  }
  EXPECT_EQ(found, cli_ids);
  // A suggested key is no label column, in the extension as in the CLI.
  session_->Rows("SELECT * FROM similar(1, filter => 'mood = ''calm''')");
  EXPECT_EQ(session_->error(), "column \"mood\" does not exist");
  const auto refused =
      RunCommand(kMocapdb + " list " + Q(postgres_->location()) + " --where \"mood = 'calm'\"");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("column \"mood\" does not exist"), std::string::npos) << refused.err;
  session_->Rows("DELETE FROM mocapdb.suggested_labels WHERE key = 'mood'");
  EXPECT_EQ(session_->error(), "");
}

TEST_F(PostgresExtensionTest, StatementTimeoutEndsALongQueryAndTheSessionGoesOn) {
  session_->Rows("SET statement_timeout = 100");
  session_->Rows("SELECT count(*) FROM similar(5, 'amss', 10, 'window', 1, exact => true)");
  EXPECT_EQ(session_->error(), "canceling statement due to statement timeout");
  EXPECT_EQ(session_->sqlstate(), "57014");
  session_->Rows("SET statement_timeout = 0");
  EXPECT_EQ(session_->Rows("SELECT count(*) FROM similar(5, k => 3)").at(0).at(0), "3");
}

// Long similar() calls (the exhaustive sliding-window AMSS that statement_timeout ends above)
// cancelled from a second connection with pg_cancel_backend, once it runs inside the engine: the
// call ends with SQLSTATE 57014 within a bound far below the query's own length, and the backend
// goes on.
TEST_F(PostgresExtensionTest, CancelFromAnotherSessionEndsALongQueryPromptly) {
  const std::string pid = session_->Rows("SELECT pg_backend_pid()").at(0).at(0);
  Session other(postgres_->location());
  using Clock = std::chrono::steady_clock;
  std::atomic<bool> finished{false};
  Clock::time_point started = Clock::now(), ended = started;
  // Twenty calls in one statement (k depends on g, so each row calls it again): one call alone
  // now ends within the half second below on a fast machine, and there was nothing to cancel.
  std::thread runner([&] {
    session_->Rows(
        "SELECT count(*) FROM generate_series(1, 20) AS g, "
        "LATERAL similar(5, 'amss', 10 + 0 * g, 'window', 1, exact => true)");
    ended = Clock::now();
    finished = true;
  });
  bool active = false;
  for (int i = 0; i < 400 && !active && !finished; ++i) {
    const auto rows = other.Rows("SELECT count(*) FROM pg_stat_activity WHERE pid = " + pid +
                                 " AND state = 'active' AND query LIKE '%similar(5, ''amss''%'");
    active = !rows.empty() && rows[0][0] == "1";
    if (!active) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  // Well inside the call: the archive read, the rerank under way.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const bool ran_long_enough = !finished;
  const Clock::time_point cancelled = Clock::now();
  const auto sent = other.Rows("SELECT pg_cancel_backend(" + pid + ")");
  runner.join();
  EXPECT_TRUE(active) << "the query never showed as active in pg_stat_activity";
  ASSERT_TRUE(ran_long_enough) << "the query ended before the cancel: nothing was tested";
  ASSERT_EQ(sent.size(), 1u) << other.error();
  EXPECT_EQ(sent[0][0], "t");
  EXPECT_EQ(session_->error(), "canceling statement due to user request");
  EXPECT_EQ(session_->sqlstate(), "57014");
  const double after_cancel_s = std::chrono::duration<double>(ended - cancelled).count();
  RecordProperty("seconds_after_cancel", std::to_string(after_cancel_s));
  EXPECT_LT(after_cancel_s, 3.0) << "the call went on after the cancel";
  // The backend goes on: the same session answers, and the same long query still runs to the
  // cancel's point and beyond (it was cut short, not broken).
  EXPECT_EQ(session_->Rows("SELECT count(*) FROM similar(5, k => 3)").at(0).at(0), "3");
  EXPECT_EQ(session_->error(), "");
  EXPECT_EQ(session_->Rows("SELECT pg_backend_pid()").at(0).at(0), pid);
}

// A resident size of a backend process from /proc/PID/status, in KiB; -1 if it cannot be read.
// The cluster runs on this machine and the tests as root, so the file is readable.
long ResidentKib(const std::string& pid, const std::string& field = "RssAnon") {
  std::ifstream in("/proc/" + pid + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  }
  return -1;
}

// Memory comes back at the end of each call: 300 similar() and similarity() calls in one
// backend, each reading the archive and running the search anew; after a warm-up the backend's
// private resident memory (RssAnon: its heap, PostgreSQL's memory contexts and the engine's
// allocations) stays flat: a least-squares slope over the samples, bounded far below what a
// call's archive read and search would leave behind if they were not freed. Not VmRSS: that
// counts the pages of shared_buffers the backend has touched (RssShmem), which grows until it
// has read every page of the archive once (measured: +18 MiB over the first 400 calls, then
// flat) and is no memory of the call. A property of the sizes, not a timing.
TEST_F(PostgresExtensionTest, MemoryComesBackAtTheEndOfEachCall) {
  const std::string pid = session_->Rows("SELECT pg_backend_pid()").at(0).at(0);
  ASSERT_GT(ResidentKib(pid), 0) << "cannot read /proc/" << pid << "/status";
  // Measured on the 174 clips (plain Release server): RssAnon 39 MiB after 100 calls, 43 MiB
  // after 300, 44-46 MiB from 500 to 1,200 calls (allocator and cache warm-up, then flat).
  constexpr int kCalls = 300, kWarmUp = 100, kEvery = 20;
  std::vector<std::pair<double, double>> samples;  // (call, KiB)
  for (int call = 1; call <= kCalls; ++call) {
    const int query = 1 + (call * 7) % 170;
    const std::string sql = call % 3 == 0
                                ? "SELECT similarity(" + std::to_string(query) + ", " +
                                      std::to_string(query + 1) + ", 'dtw') IS NOT NULL"
                                : "SELECT count(*) > 0 FROM similar(" + std::to_string(query) +
                                      (call % 3 == 1 ? ", 'altk', 10)" : ", 'amss', 5)");
    const auto rows = session_->Rows(sql);
    ASSERT_EQ(session_->error(), "") << sql;
    ASSERT_EQ(rows.size(), 1u) << sql;
    ASSERT_EQ(rows[0][0], "t") << sql;
    if (call >= kWarmUp && call % kEvery == 0) samples.emplace_back(call, ResidentKib(pid));
  }
  double mx = 0, my = 0;
  for (const auto& [x, y] : samples) mx += x, my += y;
  mx /= samples.size();
  my /= samples.size();
  double sxy = 0, sxx = 0;
  for (const auto& [x, y] : samples) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
  const double kib_per_call = sxy / sxx;
  std::string trace;
  for (const auto& [x, y] : samples) trace += std::to_string(static_cast<int>(y)) + " ";
  RecordProperty("kib_per_call", std::to_string(kib_per_call));
  RecordProperty("rss_kib", trace);
  // One call reads every motion's prepared sequences (some MiB for the 174 clips): kept, that
  // would be megabytes per call.
  EXPECT_LT(kib_per_call, 32.0) << "RssAnon (KiB) every " << kEvery << " calls: " << trace;
  EXPECT_LT(samples.back().second - samples.front().second, 8 * 1024.0) << trace;
}

}  // namespace
}  // namespace mocapdb
