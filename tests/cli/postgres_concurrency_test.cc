// A team's archive on one PostgreSQL server, under load and under failure:
// - four `mocapdb import` processes import the same 174 Bandai clips (each in another order)
//   while four `mocapdb query` processes query it, all at once: every command succeeds, no
//   motion is lost or stored twice, and `check` is healthy after;
// - imports of 696 files (four copies of the clips) killed with SIGKILL at random moments (fixed
//   seed), and the server stopped as by a power cut (pg_ctl stop -m immediate) in the middle of
//   one: nothing is half-stored (`check`
//   finds every motion whole, with its frames and prepared row), and the next import completes.
// The kill test runs its own cluster (scripts/test_postgres.sh), so that its crash touches no
// other test.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;
using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::ReadWholeFile;
using mocapdb::testing::ShellQuote;
using mocapdb::testing::TestArchive;

struct Ran {
  int exit_code = -1;
  std::string out, err;
};

// RunCommand for many threads at once: output files named by `tag`.
Ran RunTagged(const std::string& command, const std::string& tag) {
  const fs::path dir = fs::temp_directory_path();
  const std::string stem = "mocapdb_pgc_" + std::to_string(::getpid()) + "_" + tag;
  const fs::path out = dir / (stem + ".out"), err = dir / (stem + ".err");
  const std::string full =
      command + " >" + ShellQuote(out.string()) + " 2>" + ShellQuote(err.string()) + " </dev/null";
  const int raw = std::system(full.c_str());
  Ran r;
  r.exit_code = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = ReadWholeFile(out);
  r.err = ReadWholeFile(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

std::vector<std::string> BandaiFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(kBandai)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string Joined(const std::vector<std::string>& files) {
  std::string out;
  for (const std::string& f : files) out += " " + ShellQuote(f);
  return out;
}

int64_t CountOf(const std::string& db, const std::string& sql) {
  const Ran r =
      RunTagged(kMocapdb + " sql " + ShellQuote(db) + " " + ShellQuote(sql) + " --json", "count");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (r.exit_code != 0) return -1;
  return nlohmann::json::parse(r.out).at(0).begin()->get<int64_t>();
}

TEST(PostgresConcurrencyTest, FourImportersAndFourQueriersLoseNothing) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TestArchive store(ArchiveKind::kPostgres);
  MOCAPDB_REQUIRE_TEST_ARCHIVE(store);
  const std::string db = ShellQuote(store.location());
  const std::vector<std::string> files = BandaiFiles();
  ASSERT_EQ(files.size(), 174u);
  const std::vector<std::string> first(files.begin(), files.begin() + 10);
  const Ran seeded = RunTagged(kMocapdb + " import " + db + Joined(first) + " -q", "seed");
  ASSERT_EQ(seeded.exit_code, 0) << seeded.err;

  std::atomic<int> importing{4};
  std::vector<Ran> imports(4);
  std::vector<std::vector<Ran>> queries(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      std::vector<std::string> order = files;
      std::rotate(order.begin(), order.begin() + 40 * i, order.end());
      imports[i] = RunTagged(kMocapdb + " import " + db + Joined(order) + " --json -q -j 1",
                             "import" + std::to_string(i));
      --importing;
    });
    threads.emplace_back([&, i] {
      int n = 0;
      do {
        queries[i].push_back(
            RunTagged(kMocapdb + " query " + db + " --id " + std::to_string(1 + i) + " -k 5 --json",
                      "query" + std::to_string(i) + "_" + std::to_string(n++)));
      } while (importing > 0);
    });
  }
  for (std::thread& t : threads) t.join();
  int64_t inserted = 0, skipped = 0;
  for (const Ran& r : imports) {
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto summary = nlohmann::json::parse(r.out);
    inserted += summary["inserted"].get<int64_t>();
    skipped += summary["skipped"].get<int64_t>();
    // The same bytes from the same path, committed by another importer meanwhile: a skip.
    EXPECT_EQ(summary["updated"], 0) << r.out;
    EXPECT_EQ(summary["failed"], 0) << r.out;
  }
  EXPECT_EQ(inserted, 164);  // every clip stored by exactly one importer
  EXPECT_EQ(skipped, 4 * 174 - 164);
  int answered = 0;
  for (const auto& each : queries) {
    for (const Ran& r : each) {
      EXPECT_EQ(r.exit_code, 0) << r.err;
      if (r.exit_code == 0) {
        EXPECT_EQ(nlohmann::json::parse(r.out)["results"].size(), 5u);
        ++answered;
      }
    }
  }
  EXPECT_GE(answered, 4);
  EXPECT_EQ(CountOf(store.location(), "SELECT count(*) FROM motions"), 174);
  EXPECT_EQ(CountOf(store.location(), "SELECT count(DISTINCT content_hash) FROM motions"), 174);
  EXPECT_EQ(CountOf(store.location(), "SELECT count(*) FROM frames"), 174);
  const Ran check = RunTagged(kMocapdb + " check " + db, "check");
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
}

// Starts `mocapdb import` without a shell (the pid is mocapdb's own), output discarded.
// `copies` copies of the Bandai clips in `folder`, copy c ending in c extra newlines: each has
// its own bytes (nothing is skipped as already stored) and parses as its clip. Returns the count.
int WriteCopies(const fs::path& folder, int copies) {
  fs::create_directories(folder);
  int written = 0;
  for (const auto& e : fs::directory_iterator(kBandai)) {
    if (e.path().extension() != ".bvh") continue;
    const std::string bytes = ReadWholeFile(e.path());
    for (int c = 0; c < copies; ++c) {
      std::ofstream out(folder / ("copy" + std::to_string(c) + "_" + e.path().filename().string()),
                        std::ios::binary);
      out << bytes << std::string(static_cast<size_t>(c), '\n');
      ++written;
    }
  }
  return written;
}

pid_t StartImport(const std::string& location, const fs::path& folder) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(kMocapdb.c_str(), kMocapdb.c_str(), "import", location.c_str(), folder.c_str(), "-q",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

TEST(PostgresConcurrencyTest, KilledImportsAndAServerCrashLeaveNothingHalfStored) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TestArchive probe(ArchiveKind::kPostgres);
  MOCAPDB_REQUIRE_TEST_ARCHIVE(probe);
  const std::string script = std::string(MOCAPDB_SOURCE_DIR) + "/scripts/test_postgres.sh";
  const std::string dir = "/tmp/mocapdb-pg-kill-" + std::to_string(::getpid());
  const Ran started = RunTagged("bash " + ShellQuote(script) + " start " + dir, "start");
  ASSERT_EQ(started.exit_code, 0) << started.err;
  const std::string admin =
      "postgresql:///postgres?host=" + dir + "/socket&port=5432&user=postgres";
  testing::PgQuery(admin, "CREATE DATABASE killed");
  const std::string location = testing::WithDatabase(admin, "killed");
  const std::string db = ShellQuote(location);
  // Four copies of the clips (696 files, several seconds of import): a kill or the crash finds
  // an import still storing, however fast the machine.
  const fs::path folder = dir + "-in";
  const int files = WriteCopies(folder, 4);
  ASSERT_EQ(files, 4 * 174);
  const auto healthy = [&](const std::string& when) {
    const Ran check = RunTagged(kMocapdb + " check " + db + " --json", "check");
    // Exit 0: no error; warnings (a stale coarse index after a kill) are allowed.
    EXPECT_EQ(check.exit_code, 0) << when << ": " << check.out << check.err;
  };

  std::mt19937 random(20261220);
  std::uniform_int_distribution<int> delay_ms(50, 900);
  for (int kill = 0; kill < 6; ++kill) {
    const pid_t pid = StartImport(location, folder);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(random)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    healthy("after kill " + std::to_string(kill));
  }
  // The server goes down mid-import, as by a power cut, and comes back.
  const pid_t pid = StartImport(location, folder);
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  const Ran crashed = RunTagged("bash " + ShellQuote(script) + " crash " + dir, "crash");
  ASSERT_EQ(crashed.exit_code, 0) << crashed.err;
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0)
      << "the import whose server went away must fail";
  healthy("after the server crash");
  const Ran finished = RunTagged(
      kMocapdb + " import " + db + " " + ShellQuote(folder.string()) + " --json -q", "finish");
  EXPECT_EQ(finished.exit_code, 0) << finished.err;
  EXPECT_EQ(CountOf(location, "SELECT count(*) FROM motions"), files);
  EXPECT_EQ(CountOf(location, "SELECT count(*) FROM frames"), files);
  healthy("after the last import");
  RunTagged("bash " + ShellQuote(script) + " stop " + dir, "stop");
  fs::remove_all(folder);
}

}  // namespace
}  // namespace mocapdb::cli
