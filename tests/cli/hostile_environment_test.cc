// End-to-end tests of the archive under a hostile environment: a full disk (a 1.5 MB tmpfs) and a
// read-only file system (a tmpfs remounted read-only) give clear errors and leave a healthy
// archive (`mocapdb check`), and readers (`query`, `sql`) run while an import writes, never
// seeing a motion without its prepared row and never failing with "database is locked".
// Mounting needs root (CI runs as root); elsewhere the file-system tests skip and say so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::ReadWholeFile;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
using ::testing::HasSubstr;

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
const std::string kPattern = "'{dataset}_{content}_{style}_{take}'";

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

// A tmpfs of `size` mounted on a fresh folder for the test's life.
class Tmpfs {
 public:
  explicit Tmpfs(const std::string& path, const std::string& size) : path_(path) {
    std::filesystem::create_directories(path_);
    mounted_ = mount("tmpfs", path_.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
  }
  ~Tmpfs() {
    if (mounted_) umount2(path_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  bool RemountReadOnly() {
    return mount("tmpfs", path_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, nullptr) == 0;
  }

 private:
  std::string path_;
  bool mounted_ = false;
};

class HostileEnvironmentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bvh_ = dir_ / "bvh";
    auto gen = RunCommand(kMocapdb + " demo-data " + Q(bvh_));  // 32 clips, about 3 MB stored
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
  }
  TempDir dir_;
  std::string bvh_;
};

TEST_F(HostileEnvironmentTest, FullDiskFailsCleanlyAndLeavesAHealthyArchive) {
  Tmpfs disk(dir_ / "small", "1500k");
  if (!disk.mounted()) GTEST_SKIP() << "mounting a tmpfs needs root";
  const std::string db = dir_ / "small/archive.db";
  auto imp = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(bvh_) + " --labels " + kPattern +
                        " -q --json");
  EXPECT_EQ(imp.exit_code, 1) << imp.err;  // some files failed
  const nlohmann::json summary = nlohmann::json::parse(imp.out);
  const int inserted = summary["inserted"];
  EXPECT_GT(inserted, 0);
  EXPECT_GT(summary["failed"].get<int>(), 0);
  EXPECT_EQ(inserted + summary["failed"].get<int>(), 32);
  EXPECT_THAT(summary["failures"][0]["error"].get<std::string>(),
              HasSubstr("database or disk is full"));
  // Exactly the committed motions, each complete, the index matching them.
  auto check = RunCommand(kMocapdb + " check " + Q(db) + " --json");
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  auto list = RunCommand(kMocapdb + " list " + Q(db) + " --json");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(nlohmann::json::parse(list.out).size(), static_cast<size_t>(inserted));
  auto query = RunCommand(kMocapdb + " query " + Q(db) + " --id 1 -k 3 --json");
  EXPECT_EQ(query.exit_code, 0) << query.err;
}

TEST_F(HostileEnvironmentTest, ReadOnlyFileSystemReadsAndRefusesWrites) {
  Tmpfs disk(dir_ / "media", "20m");
  if (!disk.mounted()) GTEST_SKIP() << "mounting a tmpfs needs root";
  const std::string db = dir_ / "media/archive.db";
  auto imp =
      RunCommand(kMocapdb + " import " + Q(db) + " " + Q(bvh_) + " --labels " + kPattern + " -q");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const std::string before = ReadWholeFile(db);
  ASSERT_TRUE(disk.RemountReadOnly());
  // Reading works: the archive is read as immutable (no -shm can be created).
  auto list = RunCommand(kMocapdb + " list " + Q(db) + " --json");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(nlohmann::json::parse(list.out).size(), 32u);
  auto query = RunCommand(kMocapdb + " query " + Q(db) + " --id 1 -k 3 --json");
  ASSERT_EQ(query.exit_code, 0) << query.err;
  EXPECT_EQ(nlohmann::json::parse(query.out)["results"].size(), 3u);
  auto sql =
      RunCommand(kMocapdb + " sql " + Q(db) + " 'SELECT count(*) AS n FROM similar(1)' --json");
  ASSERT_EQ(sql.exit_code, 0) << sql.err;
  EXPECT_EQ(nlohmann::json::parse(sql.out)[0]["n"], 10);
  auto check = RunCommand(kMocapdb + " check " + Q(db));
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  // Writing fails with an I/O error that says why, and nothing changes.
  auto write = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(bvh_ + "/demo_walk_big_001.bvh"));
  EXPECT_EQ(write.exit_code, 6);
  EXPECT_THAT(write.err, HasSubstr("read-only? writing needs both writable"));
  EXPECT_EQ(ReadWholeFile(db), before);
}

// Readers during an import of the 174 Bandai clips: every run succeeds, the motion count only
// grows, and no motion is ever visible without its prepared row (each file is one transaction).
TEST_F(HostileEnvironmentTest, ReadersRunWhileAnImportWrites) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  const std::string db = dir_ / "busy.db";
  auto seed = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(bvh_) + " -q");
  ASSERT_EQ(seed.exit_code, 0) << seed.err;
  std::atomic<bool> done{false};
  mocapdb::testing::CommandResult import;
  std::thread writer([&] {
    import = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(kBandai) + " -j 1");
    done = true;
  });
  int runs = 0, last_count = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  for (bool last = false; !last && std::chrono::steady_clock::now() < deadline;) {
    last = done;  // one more round after the import ended
    auto counts = RunCommand(
        kMocapdb + " sql " + Q(db) +
        " 'SELECT count(*) AS n, (SELECT count(*) FROM motions m WHERE NOT EXISTS (SELECT 1 "
        "FROM prepared p WHERE p.motion_id = m.id)) AS unprepared FROM motions' --json");
    ASSERT_EQ(counts.exit_code, 0) << counts.err;
    const nlohmann::json row = nlohmann::json::parse(counts.out)[0];
    EXPECT_EQ(row["unprepared"], 0);
    EXPECT_GE(row["n"].get<int>(), last_count);
    last_count = row["n"];
    auto query = RunCommand(kMocapdb + " query " + Q(db) + " --id 1 -k 5 --json");
    ASSERT_EQ(query.exit_code, 0) << query.err;
    EXPECT_THAT(query.err, ::testing::Not(HasSubstr("locked")));
    ++runs;
  }
  writer.join();
  EXPECT_EQ(import.exit_code, 0) << import.err;
  EXPECT_THAT(import.out, HasSubstr("174 inserted"));
  EXPECT_GE(runs, 2);
  EXPECT_EQ(last_count, 32 + 174);
  auto check = RunCommand(kMocapdb + " check " + Q(db) + " --quick");
  EXPECT_EQ(check.exit_code, 0) << check.out;
}

}  // namespace
}  // namespace mocapdb::cli
