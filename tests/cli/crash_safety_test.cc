// Crash safety of the archive (issue 7): `mocapdb import` of the 174 Bandai Namco clips (with
// their preparation for the current configuration) is killed with SIGKILL at random moments, 12
// times (fixed seed); after every kill SQLite's integrity_check says "ok", `mocapdb check` finds
// no error, and the archive holds exactly the motions whose import committed: a prefix of the
// sorted file list (import writes in input order, one transaction per file), each with its
// content hash, frames and prepared row (the only warnings allowed are about the coarse index,
// which the next session updates). The next import finishes the job: 174 motions, no finding at
// all. Then the same for `mocapdb reindex` after a `mocapdb config` change: after each kill
// the prepared rows of the current configuration only grow (when at most one write batch is
// left, a further configuration is set first), and the last reindex completes them. Every reindex
// kill must happen (issue 16): each comes at a random moment within the time one full reindex
// of a copy took (measured first) or right after the run's first commit, whichever is sooner.
// Bounded: each import kill comes 30-800 ms after the start (about 5 s of killed runs); plus one
// full import and one full reindex: 10 s in a release build, under a minute with sanitizers.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "storage/content_hash.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;
using mocapdb::testing::ReadWholeFile;
using mocapdb::testing::RunCommand;
using mocapdb::testing::ShellQuote;
using mocapdb::testing::TempDir;

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
constexpr int kKills = 12;
constexpr int kReindexKills = 6;
// Motions per reindex write transaction (search::ReindexOptions::batch, the command's default).
constexpr int kReindexBatch = 64;

// Starts mocapdb with `args` (no shell: the pid is mocapdb's own), output discarded.
pid_t Start(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::string program = kMocapdb;
  argv.push_back(program.data());
  std::vector<std::string> copy = args;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDWR);
    ::dup2(null_fd, 0);
    ::dup2(null_fd, 1);
    ::dup2(null_fd, 2);
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Runs mocapdb with `args`, SIGKILLs it after `delay`, or as soon as `kill_now` (when given,
// polled every few milliseconds) says so, unless it ended before. True when killed.
bool RunAndKill(const std::vector<std::string>& args, std::chrono::milliseconds delay,
                const std::function<bool()>& kill_now = {}) {
  const pid_t pid = Start(args);
  EXPECT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + delay;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "ended with " << status;
      return false;
    }
    if (kill_now && kill_now()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

// The integer that `sql` gives on the archive at `db_path`, or -1 when it cannot be read right
// now (a reader may meet a writer's WAL recovery): for polling a running command.
int64_t CountOrMinusOne(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  int64_t out = -1;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK &&
        sqlite3_step(stmt) == SQLITE_ROW) {
      out = sqlite3_column_int64(stmt, 0);
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
  return out;
}

std::vector<std::string> Column(const std::string& db_path, const std::string& sql) {
  std::vector<std::string> out;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << db_path << ": " << sqlite3_errmsg(db);
    sqlite3_close(db);
    return out;
  }
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
  } else {
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      const unsigned char* text = sqlite3_column_text(stmt, 0);
      out.push_back(text ? reinterpret_cast<const char*>(text) : "NULL");
    }
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

// `mocapdb check DB --json` (with --quick unless `full`): fails the test on an error finding or
// on a warning whose check is not in `allowed`; returns the parsed report.
nlohmann::json CheckHealthy(const std::string& db, const std::vector<std::string>& allowed,
                            bool full, const std::string& when) {
  const auto r =
      RunCommand(kMocapdb + " check " + ShellQuote(db) + " --json" + (full ? "" : " --quick"));
  EXPECT_EQ(r.exit_code, 0) << when << ": " << r.out << r.err;
  nlohmann::json report = nlohmann::json::parse(r.out, nullptr, false);
  if (report.is_discarded()) {
    ADD_FAILURE() << when << ": check printed no JSON: " << r.out << r.err;
    return report;
  }
  for (const auto& f : report["findings"]) {
    const std::string check = f["check"];
    EXPECT_TRUE(f["severity"] == "warning" &&
                std::find(allowed.begin(), allowed.end(), check) != allowed.end())
        << when << ": " << f.dump();
  }
  return report;
}

class CrashSafetyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    for (const auto& entry : fs::directory_iterator(kBandai)) {
      if (entry.path().extension() == ".bvh") files_.push_back(entry.path());
    }
    std::sort(files_.begin(), files_.end());
    ASSERT_EQ(files_.size(), 174u);
    db_ = dir_ / "bandai.mocapdb";
  }

  // After a kill: SQLite's check, mocapdb's check, and the committed motions are a prefix of the
  // input order, each with its file's content hash. Returns the motion count.
  size_t VerifyImport(const std::string& when) {
    if (!fs::exists(db_)) return 0;  // killed before the archive was created
    EXPECT_EQ(Column(db_, "PRAGMA integrity_check"), std::vector<std::string>{"ok"}) << when;
    // Killed while the schema was being created: each migration step is one transaction, so
    // the archive is at an older version with no motions, and the next import migrates it
    // (a read-only check refuses an older schema, so it is not run then).
    const std::vector<std::string> version = Column(db_, "PRAGMA user_version");
    if (version != std::vector<std::string>{"5"}) {  // the current schema
      if (version.at(0) != "0") {
        EXPECT_EQ(Column(db_, "SELECT count(*) FROM motions"), std::vector<std::string>{"0"});
      }
      return 0;
    }
    const std::vector<std::string> names = Column(db_, "SELECT name FROM motions ORDER BY id");
    const std::vector<std::string> hashes =
        Column(db_, "SELECT content_hash FROM motions ORDER BY id");
    EXPECT_LE(names.size(), files_.size());
    for (size_t i = 0; i < names.size() && i < files_.size(); ++i) {
      EXPECT_EQ(names[i], files_[i].stem().string()) << when << ": motion " << i + 1;
      EXPECT_EQ(hashes[i], ContentHash(ReadWholeFile(files_[i]))) << when << ": " << names[i];
    }
    const nlohmann::json report = CheckHealthy(db_, {"index"}, /*full=*/false, when);
    if (report.is_object()) {
      EXPECT_EQ(report["motions"], names.size()) << when;
    }
    return names.size();
  }

  std::vector<std::string> ImportArgs() const {
    return {"import", db_,  kBandai, "--labels", "{dataset}_{content}_{style}_{take}",
            "-q",     "-j", "2"};
  }

  TempDir dir_;
  std::string db_;
  std::vector<fs::path> files_;
};

TEST_F(CrashSafetyTest, KilledImportsAndReindexesLeaveACompleteArchive) {
  std::mt19937 random(20240507);
  std::uniform_int_distribution<int> delay_ms(30, 800);
  size_t before = 0;
  int killed = 0;
  for (int k = 0; k < kKills; ++k) {
    const int delay = delay_ms(random);
    killed += RunAndKill(ImportArgs(), std::chrono::milliseconds(delay));
    const std::string when =
        "import kill " + std::to_string(k + 1) + " at " + std::to_string(delay) + " ms";
    const size_t now = VerifyImport(when);
    EXPECT_GE(now, before) << when << ": committed motions were lost";
    before = now;
  }
  EXPECT_GT(killed, 0) << "every import ended before its kill: nothing was tested";
  RecordProperty("import_kills", killed);
  RecordProperty("motions_after_kills", static_cast<int>(before));

  // The next import finishes the job.
  const auto finish = RunCommand(kMocapdb + " import " + ShellQuote(db_) + " " +
                                 ShellQuote(kBandai) + " -q -j 2 --json");
  ASSERT_EQ(finish.exit_code, 0) << finish.err;
  const nlohmann::json summary = nlohmann::json::parse(finish.out);
  EXPECT_EQ(summary["inserted"].get<int>() + summary["skipped"].get<int>(), 174) << finish.out;
  EXPECT_EQ(summary["failed"], 0);
  EXPECT_EQ(VerifyImport("after the last import"), 174u);
  nlohmann::json report = CheckHealthy(db_, {}, /*full=*/true, "after the last import");
  EXPECT_EQ(report["preparations_checked"], 174);
  EXPECT_EQ(report["index_checked"], true);

  // A new configuration, then killed reindexes.
  const auto config = RunCommand(kMocapdb + " config " + ShellQuote(db_) + " --arm-weight 1 -q");
  ASSERT_EQ(config.exit_code, 0) << config.err;
  const std::string current_prepared =
      "SELECT count(*) FROM prepared WHERE configuration_id = (SELECT CAST(value AS INTEGER) "
      "FROM meta WHERE key = 'current_configuration')";
  int prepared_before = std::stoi(Column(db_, current_prepared).at(0));
  // A full reindex of a copy says how long one takes with this build on this machine (0.5 s in
  // a release build); the kills come at random moments within that time.
  const std::string calibration = dir_ / "calibration.mocapdb";
  fs::copy_file(db_, calibration);
  const auto start = std::chrono::steady_clock::now();
  ASSERT_FALSE(RunAndKill({"reindex", calibration, "-q", "-j", "2"}, std::chrono::minutes(2)));
  const int full_ms =
      std::max(20, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::steady_clock::now() - start)
                                        .count()));
  RecordProperty("reindex_ms", full_ms);
  std::uniform_int_distribution<int> reindex_delay_ms(full_ms / 20, full_ms * 9 / 10);
  int reindex_killed = 0;
  double arm_weight = 1;
  for (int k = 0; k < kReindexKills; ++k) {
    if (174 - prepared_before <= kReindexBatch) {
      // At most one write transaction left: a further configuration gives the next kill a
      // whole reindex to interrupt (so that a kill after the run's first commit still finds it
      // preparing the next batch). Steps of 0.1 from 1 never reach the default's arm weight 2
      // (a configuration import already prepared).
      arm_weight += 0.1;
      const auto next = RunCommand(kMocapdb + " config " + ShellQuote(db_) + " -q --arm-weight " +
                                   std::to_string(arm_weight));
      ASSERT_EQ(next.exit_code, 0) << next.err;
      prepared_before = std::stoi(Column(db_, current_prepared).at(0));
      ASSERT_EQ(prepared_before, 0);
    }
    // The kill comes at a random moment within a full reindex's time, or right after the run's
    // first commit if that comes sooner: then at least one batch is still to prepare, so the
    // kill always finds the run working, however fast or slow this machine is today.
    const int delay = reindex_delay_ms(random);
    bool after_commit = false;
    const int64_t before_run = prepared_before;
    const bool killed =
        RunAndKill({"reindex", db_, "-q", "-j", "2"}, std::chrono::milliseconds(delay), [&] {
          after_commit = CountOrMinusOne(db_, current_prepared) > before_run;
          return after_commit;
        });
    reindex_killed += killed;
    const std::string when =
        "reindex kill " + std::to_string(k + 1) + " at " +
        (after_commit ? std::string("its first commit") : std::to_string(delay) + " ms");
    EXPECT_TRUE(killed) << when << ": the reindex ended before its kill";
    EXPECT_EQ(Column(db_, "PRAGMA integrity_check"), std::vector<std::string>{"ok"}) << when;
    EXPECT_EQ(Column(db_, "SELECT count(*) FROM motions"), std::vector<std::string>{"174"});
    const int prepared_now = std::stoi(Column(db_, current_prepared).at(0));
    EXPECT_GE(prepared_now, prepared_before) << when;
    prepared_before = prepared_now;
    CheckHealthy(db_, {"preparation", "index"}, /*full=*/false, when);
  }
  RecordProperty("reindex_kills", reindex_killed);
  EXPECT_EQ(reindex_killed, kReindexKills) << "every reindex must be killed while it works";
  const auto reindex = RunCommand(kMocapdb + " reindex " + ShellQuote(db_) + " -q");
  ASSERT_EQ(reindex.exit_code, 0) << reindex.err;
  EXPECT_EQ(Column(db_, current_prepared), std::vector<std::string>{"174"});
  report = CheckHealthy(db_, {}, /*full=*/true, "after the last reindex");
  EXPECT_TRUE(report["findings"].empty()) << report.dump();
}

}  // namespace
}  // namespace mocapdb::cli
