// Read replicas of a PostgreSQL archive (storage/internal/postgres_backend.h, README "Beyond one
// machine"), on real servers: a primary and a hot standby made from it by pg_basebackup -R,
// streaming on distinct ports of 127.0.0.1, started and stopped by the test
// (scripts/test_postgres.sh start-replicas / stop-replicas, whatever happens). Through one
// multi-host URI:
// - reads go to the standby (its table statistics count the scans, the primary's do not) and
//   writes (`sql --write` too) to the primary, none for a query whose stored index is current;
//   the standby's top 10 for 20 queries equal the primary's, and its stored coarse index is
//   the primary's (same fingerprint);
// - the standby alone: `query` answers (the read-only handling covers the index it cannot
//   save), `import` and `rm` fail naming it as a hot standby;
// - an import on the primary while the standby is queried: every query answers, and the
//   standby never shows a motion without its frames and prepared row;
// - the primary stopped: imports fail naming both hosts, queries go on from the standby; the
//   standby promoted: imports go on there through the same URI.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/testing/free_port.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;
using mocapdb::testing::CommandResult;
using mocapdb::testing::FreePort;
using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::PgQuery;
using mocapdb::testing::RunCommand;
using mocapdb::testing::ShellQuote;
using mocapdb::testing::TestArchive;

const std::string kScript = std::string(MOCAPDB_SOURCE_DIR) + "/scripts/test_postgres.sh";

// The primary and the standby, stopped and removed when the test ends however it ends.
class Replicas {
 public:
  Replicas() : dir_("/tmp/mocapdb-pg-replicas-" + std::to_string(::getpid())) {
    port1_ = FreePort();
    port2_ = FreePort();
    while (port2_ == port1_) port2_ = FreePort();
    const CommandResult r = RunCommand("bash " + ShellQuote(kScript) + " start-replicas " + dir_ +
                                       " " + std::to_string(port1_) + " " + std::to_string(port2_));
    started_ = r.exit_code == 0;
    error_ = r.err;
    both_ = r.out.substr(0, r.out.find('\n'));
  }
  ~Replicas() { (void)RunCommand("bash " + ShellQuote(kScript) + " stop-replicas " + dir_); }
  Replicas(const Replicas&) = delete;
  Replicas& operator=(const Replicas&) = delete;

  bool started() const { return started_; }
  const std::string& error() const { return error_; }
  // postgresql://postgres@127.0.0.1:P1,127.0.0.1:P2/postgres
  const std::string& both() const { return both_; }
  std::string primary() const { return Single(port1_); }
  std::string standby() const { return Single(port2_); }
  std::string port1() const { return std::to_string(port1_); }
  std::string port2() const { return std::to_string(port2_); }
  bool Run(const std::string& action) const {
    return RunCommand("bash " + ShellQuote(kScript) + " " + action + " " + dir_).exit_code == 0;
  }

 private:
  static std::string Single(int port) {
    return "postgresql://postgres@127.0.0.1:" + std::to_string(port) + "/postgres";
  }
  std::string dir_;
  int port1_ = 0, port2_ = 0;
  bool started_ = false;
  std::string error_, both_;
};

// Waits until the standby has replayed everything the primary wrote so far.
bool WaitForReplay(const Replicas& replicas) {
  const std::vector<std::string> lsn = PgQuery(replicas.primary(), "SELECT pg_current_wal_lsn()");
  if (lsn.size() != 1) return false;
  for (int i = 0; i < 200; ++i) {
    const std::vector<std::string> done =
        PgQuery(replicas.standby(), "SELECT pg_last_wal_replay_lsn() >= '" + lsn[0] + "'::pg_lsn");
    if (done.size() == 1 && done[0] == "t") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::vector<std::string> BandaiFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(kBandai)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string Joined(const std::vector<std::string>& files, size_t from, size_t to) {
  std::string out;
  for (size_t i = from; i < to; ++i) out += " " + ShellQuote(files[i]);
  return out;
}

// The ranked results of `mocapdb query DB --id ID -k 10 --json`, or null on failure.
nlohmann::json TopTen(const std::string& db, int id, std::string* error = nullptr) {
  const CommandResult r = RunCommand(kMocapdb + " query " + ShellQuote(db) + " --id " +
                                     std::to_string(id) + " -k 10 --json");
  if (r.exit_code != 0) {
    if (error != nullptr) *error = r.err;
    return nullptr;
  }
  return nlohmann::json::parse(r.out).at("results");
}

// Scans of mocapdb.prepared that the server at `location` has counted.
int64_t PreparedScans(const std::string& location) {
  const std::vector<std::string> n =
      PgQuery(location,
              "SELECT coalesce(seq_scan, 0) + coalesce(idx_scan, 0) FROM pg_stat_user_tables "
              "WHERE schemaname = 'mocapdb' AND relname = 'prepared'");
  return n.size() == 1 ? std::stoll(n[0]) : -1;
}

// PreparedScans once two reads 200 ms apart agree (a server process counts its scans when
// it ends, which may be just after its client has gone).
int64_t SettledScans(const std::string& location) {
  int64_t last = PreparedScans(location);
  for (int i = 0; i < 25; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const int64_t now = PreparedScans(location);
    if (now == last) return now;
    last = now;
  }
  return last;
}

// The first column of the one row of `mocapdb sql DB "SQL" --json`, as text.
std::string SqlValue(const std::string& db, const std::string& sql) {
  const CommandResult r =
      RunCommand(kMocapdb + " sql " + ShellQuote(db) + " " + ShellQuote(sql) + " --json");
  EXPECT_EQ(r.exit_code, 0) << sql << ": " << r.err;
  if (r.exit_code != 0) return "";
  return nlohmann::json::parse(r.out).at(0).begin()->dump();
}

TEST(PostgresReplicasTest, StandbyAnswersAsThePrimaryAndTakesOverAfterFailover) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TestArchive probe(ArchiveKind::kPostgres);  // PostgreSQL configured (or skip / fail under CI)
  MOCAPDB_REQUIRE_TEST_ARCHIVE(probe);
  Replicas replicas;
  ASSERT_TRUE(replicas.started()) << replicas.error();
  const std::string both = replicas.both();
  ASSERT_EQ(both, "postgresql://postgres@127.0.0.1:" + replicas.port1() +
                      ",127.0.0.1:" + replicas.port2() + "/postgres");
  const std::vector<std::string> files = BandaiFiles();
  ASSERT_EQ(files.size(), 174u);

  // Import through the multi-host URI: the rows land on the primary.
  const CommandResult imported =
      RunCommand(kMocapdb + " import " + ShellQuote(both) + Joined(files, 0, 60) + " --json -q");
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  EXPECT_EQ(nlohmann::json::parse(imported.out)["inserted"], 60);
  // The primary's session saves its coarse index there.
  const nlohmann::json first = TopTen(replicas.primary(), 1);
  ASSERT_FALSE(first.is_null());
  ASSERT_TRUE(WaitForReplay(replicas));
  EXPECT_EQ(PgQuery(replicas.standby(), "SELECT count(*) FROM mocapdb.motions"),
            std::vector<std::string>{"60"});
  ASSERT_EQ(PgQuery(replicas.primary(), "SELECT count(*) FROM mocapdb.coarse_index"),
            std::vector<std::string>{"1"});
  EXPECT_EQ(PgQuery(replicas.standby(), "SELECT fingerprint FROM mocapdb.coarse_index"),
            PgQuery(replicas.primary(), "SELECT fingerprint FROM mocapdb.coarse_index"));

  // Reads go to the standby: a read-only handle connects there, and the 20 queries of a
  // writable handle (query opens writable, for the indexes it may save) scan the standby's
  // prepared rows, never the primary's.
  EXPECT_EQ(SqlValue(both, "SELECT pg_is_in_recovery()"), "1");
  const CommandResult written = RunCommand(kMocapdb + " sql " + ShellQuote(both) +
                                           " 'SELECT pg_is_in_recovery()' --write --json");
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_EQ(nlohmann::json::parse(written.out).at(0).begin()->dump(), "0")
      << "sql --write goes to the primary";
  const std::string saved = "SELECT xmin::text FROM mocapdb.coarse_index";
  const std::vector<std::string> saved_before = PgQuery(replicas.primary(), saved);
  const int64_t primary_scans = SettledScans(replicas.primary());
  const int64_t standby_scans = SettledScans(replicas.standby());
  std::vector<nlohmann::json> on_standby;
  for (int id = 1; id <= 20; ++id) {
    std::string error;
    on_standby.push_back(TopTen(both, id, &error));
    ASSERT_FALSE(on_standby.back().is_null()) << error;
    EXPECT_EQ(on_standby.back().size(), 10u);
  }
  EXPECT_EQ(SettledScans(replicas.primary()), primary_scans)
      << "a query through the multi-host URI read the primary's prepared rows";
  EXPECT_GE(SettledScans(replicas.standby()), standby_scans + 20);
  // A session that loads the stored index as it is saves nothing (no write to the primary).
  EXPECT_EQ(PgQuery(replicas.primary(), saved), saved_before);
  for (int id = 1; id <= 20; ++id) {
    EXPECT_EQ(on_standby[id - 1], TopTen(replicas.primary(), id)) << "query " << id;
  }

  // The standby alone: queries answer, writes fail naming it.
  std::string error;
  EXPECT_EQ(TopTen(replicas.standby(), 3, &error), TopTen(replicas.primary(), 3)) << error;
  const CommandResult refused = RunCommand(kMocapdb + " import " + ShellQuote(replicas.standby()) +
                                           " " + ShellQuote(files[60]));
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find("127.0.0.1:" + replicas.port2()), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("hot standby"), std::string::npos) << refused.err;
  const CommandResult not_removed =
      RunCommand(kMocapdb + " rm " + ShellQuote(replicas.standby()) + " 1");
  EXPECT_NE(not_removed.exit_code, 0);
  EXPECT_NE(not_removed.err.find("hot standby"), std::string::npos) << not_removed.err;

  // An import on the primary while the standby answers queries: each query answers, and the
  // standby shows whole motions only (frames and prepared row with every motion), never fewer
  // than it showed before.
  std::atomic<bool> importing{true};
  CommandResult during;
  std::thread importer([&] {
    during = RunCommand(kMocapdb + " import " + ShellQuote(both) + Joined(files, 60, 90) +
                        " --json -q -j 1");
    importing = false;
  });
  const std::string whole =
      "SELECT count(*) * 1000 + count(*) FILTER (WHERE NOT EXISTS (SELECT 1 FROM frames AS f "
      "WHERE f.motion_id = m.id) OR NOT EXISTS (SELECT 1 FROM prepared AS p WHERE p.motion_id "
      "= m.id)) FROM motions AS m";
  int64_t seen = 60, rounds = 0;
  do {
    const std::string value = SqlValue(both, whole);
    ASSERT_FALSE(value.empty());
    const int64_t encoded = std::stoll(value);
    EXPECT_EQ(encoded % 1000, 0) << "the standby shows a motion without its frames or row";
    EXPECT_GE(encoded / 1000, seen);
    seen = encoded / 1000;
    const nlohmann::json top = TopTen(both, 1 + rounds % 20, &error);
    ASSERT_FALSE(top.is_null()) << error;
    EXPECT_EQ(top.size(), 10u);
    ++rounds;
  } while (importing);
  importer.join();
  ASSERT_EQ(during.exit_code, 0) << during.err;
  EXPECT_EQ(nlohmann::json::parse(during.out)["inserted"], 30);
  EXPECT_GE(rounds, 1);
  ASSERT_TRUE(WaitForReplay(replicas));
  EXPECT_EQ(SqlValue(both, "SELECT count(*) FROM motions"), "90");
  for (int id : {1, 61, 89}) EXPECT_EQ(TopTen(both, id), TopTen(replicas.primary(), id)) << id;

  // The primary goes down: writes fail naming every host, reads go on from the standby.
  const nlohmann::json before = TopTen(replicas.primary(), 2);
  ASSERT_TRUE(replicas.Run("stop-primary"));
  const CommandResult lost =
      RunCommand(kMocapdb + " import " + ShellQuote(both) + " " + ShellQuote(files[90]));
  EXPECT_NE(lost.exit_code, 0);
  EXPECT_NE(lost.err.find("127.0.0.1:" + replicas.port1() + ",127.0.0.1:" + replicas.port2()),
            std::string::npos)
      << lost.err;
  EXPECT_EQ(TopTen(both, 2, &error), before) << error;

  // The standby promoted: the same URI imports there.
  ASSERT_TRUE(replicas.Run("promote"));
  const CommandResult after =
      RunCommand(kMocapdb + " import " + ShellQuote(both) + Joined(files, 90, 100) + " --json -q");
  ASSERT_EQ(after.exit_code, 0) << after.err;
  const nlohmann::json summary = nlohmann::json::parse(after.out);
  EXPECT_EQ(summary["inserted"], 10);
  EXPECT_EQ(SqlValue(both, "SELECT pg_is_in_recovery()"), "0");
  EXPECT_EQ(SqlValue(both, "SELECT count(*) FROM motions"), "100");
  // Ids go on from the promoted server's sequence, which skips the values the old primary had
  // reserved but not yet logged as used (PostgreSQL logs sequences ahead): not 91.
  const int new_id = summary["results"].at(0)["motion_id"].get<int>();
  EXPECT_GT(new_id, 90);
  const nlohmann::json promoted = TopTen(both, new_id, &error);
  ASSERT_FALSE(promoted.is_null()) << error;
  EXPECT_EQ(promoted.size(), 10u);
}

}  // namespace
}  // namespace mocapdb::cli
