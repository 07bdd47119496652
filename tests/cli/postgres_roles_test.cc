// The server's roles through the CLI (README: "Roles are the server's"): a role granted only
// SELECT (the README's grants) lists, reads, queries and exports the archive, and every command
// that writes (import, rm, config with new settings and --default, reindex) fails with "role
// NAME may only read this archive (permission denied ...)", exit 8, and sql --write with the
// server's "permission denied", exit 8 too, leaving every row of the archive as it was; a writer
// role (no superuser) imports, reconfigures, reindexes and removes. Real server: the tests' cluster
// (tests/testing/test_archive.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/exit_codes.h"
#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TestArchive;

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

class PostgresRolesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    MOCAPDB_REQUIRE_TEST_ARCHIVE(store_);
    std::filesystem::create_directories(clips_);
    for (const char* name : {"dataset-1_walk_active_001", "dataset-1_run_active_001",
                             "dataset-1_bow_active_001", "dataset-1_kick_normal_001"}) {
      std::filesystem::copy_file(kBandai + "/" + name + ".bvh",
                                 clips_ / (std::string(name) + ".bvh"));
    }
    const auto imported =
        RunCommand(kMocapdb + " import " + Q(store_.location()) + " " + Q(clips_.string()) +
                   " --labels '{dataset}_{content}_{style}_{take}' -q");
    ASSERT_EQ(imported.exit_code, 0) << imported.err;
    tag_ = std::to_string(::getpid());
    reader_ = "mocapdb_cli_reader_" + tag_;
    writer_ = "mocapdb_cli_writer_" + tag_;
    store_.Sql("DROP ROLE IF EXISTS " + reader_ + "; DROP ROLE IF EXISTS " + writer_ + ";" +
               "CREATE ROLE " + reader_ + " LOGIN; CREATE ROLE " + writer_ + " LOGIN;" +
               "GRANT USAGE ON SCHEMA mocapdb TO " + reader_ + ", " + writer_ + ";" +
               "GRANT SELECT ON ALL TABLES IN SCHEMA mocapdb TO " + reader_ + ";" +
               "GRANT SELECT, INSERT, UPDATE, DELETE ON ALL TABLES IN SCHEMA mocapdb TO " +
               writer_ + ";");
  }
  void TearDown() override {
    if (reader_.empty()) return;
    store_.Sql("DROP OWNED BY " + reader_ + ", " + writer_ + "; DROP ROLE " + reader_ +
               "; DROP ROLE " + writer_);
    std::error_code ignored;
    std::filesystem::remove_all(clips_, ignored);
  }
  std::string As(const std::string& role) const { return Q(store_.location() + "&user=" + role); }
  // Every row of every table of the archive, read as the superuser.
  std::string Dump() const {
    Result<Archive> archive = Archive::Open(store_.location(), OpenOptions());
    EXPECT_TRUE(archive.ok()) << archive.status().ToString();
    return archive.ok() ? mocapdb::testing::DumpAny(store_, *archive) : "";
  }

  TestArchive store_{ArchiveKind::kPostgres};
  std::filesystem::path clips_ =
      std::filesystem::path(::testing::TempDir()) / ("mocapdb_roles_" + std::to_string(::getpid()));
  std::string tag_, reader_, writer_;
};

TEST_F(PostgresRolesTest, AReaderReadsButEveryWriteCommandIsRefusedAndWritesNothing) {
  const std::string db = As(reader_);
  // What a reader may do.
  const auto listed = RunCommand(kMocapdb + " list " + db + " --json");
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_EQ(nlohmann::json::parse(listed.out).size(), 4u);
  for (const std::string& read :
       {"info " + db + " 1", "query " + db + " --id 1 -k 2 --json", "config " + db, "check " + db,
        "sql " + db + " 'SELECT count(*) FROM motions'"}) {
    const auto r = RunCommand(kMocapdb + " " + read);
    EXPECT_EQ(r.exit_code, 0) << read << ": " << r.err;
  }
  const std::string bvh = clips_.string() + "/exported.bvh";
  const auto exported = RunCommand(kMocapdb + " export " + db + " 2 -o " + Q(bvh));
  EXPECT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_GT(std::filesystem::exists(bvh) ? std::filesystem::file_size(bvh) : 0, 1000u);
  std::filesystem::remove(bvh);

  // Every command that writes.
  const std::string before = Dump();
  ASSERT_NE(before.find("dataset-1_walk_active_001"), std::string::npos);
  const std::string other = kBandai + "/dataset-1_dash_sad_001.bvh";
  const std::string expected = "role " + reader_ + " may only read this archive (permission denied";
  for (const std::string& write : {
           "import " + db + " " + Q(other) + " -q",
           "import " + db + " " + Q(clips_.string()) + " --labels '{content}' -q",  // updates
           "rm " + db + " 1",
           "rm " + db + " 1 2 3 4",
           "config " + db + " --segments 12",
           "config " + db + " --default",
       }) {
    SCOPED_TRACE(write);
    const auto r = RunCommand(kMocapdb + " " + write);
    EXPECT_EQ(r.exit_code, kExitNotSupported) << r.out;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(Dump(), before);
  }
  // The user's own SQL meets the server's refusal, in one transaction.
  const auto sql =
      RunCommand(kMocapdb + " sql " + db + " --write 'DELETE FROM frames; DELETE FROM labels'");
  EXPECT_EQ(sql.exit_code, kExitNotSupported) << sql.out;  // as every other refused write
  EXPECT_NE(sql.err.find("permission denied for table frames: nothing was changed"),
            std::string::npos)
      << sql.err;
  EXPECT_EQ(Dump(), before);
  // reindex with something to do: the owner changes the configuration, the reader cannot
  // prepare the motions for it.
  const auto set = RunCommand(kMocapdb + " config " + Q(store_.location()) + " --segments 12 -q");
  ASSERT_EQ(set.exit_code, 0) << set.err;
  const std::string stale = Dump();
  const auto reindex = RunCommand(kMocapdb + " reindex " + db + " -q");
  EXPECT_EQ(reindex.exit_code, kExitNotSupported) << reindex.out;
  EXPECT_NE(reindex.err.find(expected), std::string::npos) << reindex.err;
  EXPECT_EQ(Dump(), stale);
  // ... and reading the stale archive says what to do, without writing either.
  const auto query = RunCommand(kMocapdb + " query " + db + " --id 1 -k 2");
  EXPECT_EQ(query.exit_code, kExitNotSupported) << query.err;
  EXPECT_NE(query.err.find("mocapdb reindex"), std::string::npos) << query.err;
  EXPECT_EQ(Dump(), stale);
}

TEST_F(PostgresRolesTest, AWriterWhoIsNoSuperuserImportsReindexesAndRemoves) {
  EXPECT_EQ(store_.Sql("SELECT rolsuper::text FROM pg_roles WHERE rolname = '" + writer_ + "'"),
            std::vector<std::string>{"false"});
  const std::string db = As(writer_);
  const auto imported = RunCommand(kMocapdb + " import " + db + " " +
                                   Q(kBandai + "/dataset-1_dash_sad_001.bvh") + " --json -q");
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  EXPECT_EQ(nlohmann::json::parse(imported.out)["inserted"], 1);
  const auto set = RunCommand(kMocapdb + " config " + db + " --segments 12 -q");
  EXPECT_EQ(set.exit_code, 0) << set.err;
  const auto reindex = RunCommand(kMocapdb + " reindex " + db + " -q");
  EXPECT_EQ(reindex.exit_code, 0) << reindex.err;
  const auto query = RunCommand(kMocapdb + " query " + db + " --id 1 -k 2 --json");
  EXPECT_EQ(query.exit_code, 0) << query.err;
  const auto removed = RunCommand(kMocapdb + " rm " + db + " 5");
  EXPECT_EQ(removed.exit_code, 0) << removed.err;
  const auto check = RunCommand(kMocapdb + " check " + db);
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
  EXPECT_EQ(store_.Sql("SELECT count(*) FROM mocapdb.motions"), std::vector<std::string>{"4"});
}

}  // namespace
}  // namespace mocapdb::cli
