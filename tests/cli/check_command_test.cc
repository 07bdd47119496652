// End-to-end tests of `mocapdb check DB` (cli/check_command.cc): on the generated demo archive
// healthy, then damaged with raw SQL on a copy: each damage is reported (table and --json) with
// exit status 5, warnings alone keep exit status 0, and files that are no archive get the open
// errors' exit statuses. The engine-level checks (sequences equal a fresh preparation with the
// current configuration, the index decodes and matches) are exercised here.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/exit_codes.h"
#include "tests/testing/run_command.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;
using mocapdb::testing::RunCommand;
using mocapdb::testing::ShellQuote;
using mocapdb::testing::TempDir;
using ::testing::HasSubstr;
using ::testing::StartsWith;

using mocapdb::testing::kMocapdb;

class CheckCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_ = dir_ / "demo.mocapdb";
    const auto gen = RunCommand(kMocapdb + " demo-data " + ShellQuote(dir_ / "bvh") + " --takes 1");
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    const auto imp = RunCommand(kMocapdb + " import " + ShellQuote(db_) + " " +
                                ShellQuote(dir_ / "bvh") + " -q");
    ASSERT_EQ(imp.exit_code, 0) << imp.err;
  }

  // A copy of the archive with `sql` run on it (foreign keys off).
  std::string Damaged(const std::string& sql) {
    const std::string copy = dir_ / ("copy" + std::to_string(copies_++) + ".mocapdb");
    fs::copy_file(db_, copy);
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(copy.c_str(), &db), SQLITE_OK);
    char* error = nullptr;
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK)
        << sql << ": " << (error ? error : "");
    sqlite3_free(error);
    sqlite3_close(db);
    return copy;
  }

  // `mocapdb check PATH --json FLAGS`, expecting `exit_code`.
  nlohmann::json CheckJson(const std::string& path, int exit_code, const std::string& flags = "") {
    const auto r = RunCommand(kMocapdb + " check " + ShellQuote(path) + " --json " + flags);
    EXPECT_EQ(r.exit_code, exit_code) << r.out << r.err;
    nlohmann::json report = nlohmann::json::parse(r.out, nullptr, false);
    EXPECT_FALSE(report.is_discarded()) << r.out << r.err;
    return report;
  }

  TempDir dir_;
  std::string db_;
  int copies_ = 0;
};

TEST_F(CheckCommandTest, HealthyArchive) {
  const auto table = RunCommand(kMocapdb + " check " + ShellQuote(db_));
  EXPECT_EQ(table.exit_code, kExitOk) << table.err;
  EXPECT_EQ(table.out,
            "healthy: 16 motions, 16 preparations, index checked; 0 errors, 0 warnings\n");
  const nlohmann::json report = CheckJson(db_, kExitOk);
  EXPECT_EQ(report["healthy"], true);
  EXPECT_EQ(report["motions"], 16);
  EXPECT_EQ(report["preparations_checked"], 16);
  EXPECT_EQ(report["index_checked"], true);
  EXPECT_EQ(report["errors"], 0);
  EXPECT_EQ(report["warnings"], 0);
  EXPECT_EQ(report["configuration"]["id"], 1);
  EXPECT_THAT(report["configuration"]["key"].get<std::string>(), StartsWith("search=1|"));
  EXPECT_TRUE(report["findings"].empty());
}

TEST_F(CheckCommandTest, TruncatedBlobIsReportedWithExitFive) {
  const std::string copy =
      Damaged("UPDATE frames SET positions = substr(positions, 1, 100) WHERE motion_id = 3");
  const auto table = RunCommand(kMocapdb + " check " + ShellQuote(copy));
  EXPECT_EQ(table.exit_code, kExitCorruption);
  EXPECT_THAT(table.out, HasSubstr("error     frames  3 "));
  EXPECT_THAT(table.out, HasSubstr("positions blob has 100 bytes, expected "));
  EXPECT_THAT(table.out,
              HasSubstr("DAMAGED: 16 motions, 16 preparations, index checked; 1 errors"));
  const nlohmann::json report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  const nlohmann::json& f = report["findings"][0];
  EXPECT_EQ(f["severity"], "error");
  EXPECT_EQ(f["check"], "frames");
  EXPECT_EQ(f["motion_id"], 3);
  EXPECT_FALSE(f["motion_name"].get<std::string>().empty());
  EXPECT_EQ(report["healthy"], false);
}

TEST_F(CheckCommandTest, SequencesOfAnotherMotionDoNotMatchTheConfiguration) {
  // Motion 1's row holds motion 2's sequences: they decode, so only the full check sees it.
  const std::string copy = Damaged(
      "UPDATE prepared SET sequences = (SELECT sequences FROM prepared WHERE motion_id = 2) "
      "WHERE motion_id = 1");
  const nlohmann::json full = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(full["findings"].size(), 1u) << full.dump();
  EXPECT_EQ(full["findings"][0]["check"], "preparation");
  EXPECT_EQ(full["findings"][0]["motion_id"], 1);
  EXPECT_THAT(full["findings"][0]["message"].get<std::string>(),
              StartsWith("stored sequences do not match the current configuration: "));
  const nlohmann::json quick = CheckJson(copy, kExitOk, "--quick");
  EXPECT_TRUE(quick["findings"].empty()) << quick.dump();
}

TEST_F(CheckCommandTest, UndecodableSequencesAreReportedEvenWhenQuick) {
  const std::string copy =
      Damaged("UPDATE prepared SET sequences = CAST('MCPRxx' AS BLOB) WHERE motion_id = 5");
  const nlohmann::json report = CheckJson(copy, kExitCorruption, "--quick");
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["check"], "preparation");
  EXPECT_EQ(report["findings"][0]["motion_id"], 5);
  EXPECT_EQ(report["findings"][0]["message"],
            "prepared blob: truncated: header needs 12 bytes, has 6");
}

TEST_F(CheckCommandTest, SummaryOfAnotherLengthThanItsSequencesIsAnErrorEvenWhenQuick) {
  const std::string copy = Damaged("UPDATE prepared SET summary = zeroblob(8) WHERE motion_id = 2");
  const nlohmann::json report = CheckJson(copy, kExitCorruption, "--quick");
  bool found = false;
  for (const auto& f : report["findings"]) {
    if (f["check"] == "preparation" && f["motion_id"] == 2) {
      found = true;
      EXPECT_THAT(f["message"].get<std::string>(),
                  ::testing::HasSubstr("summary has 2 values, its sequences ("));
    }
  }
  EXPECT_TRUE(found) << report.dump();
}

TEST_F(CheckCommandTest, CorruptIndexIsAnError) {
  const std::string copy = Damaged("UPDATE coarse_index SET data = x'00010203'");
  const nlohmann::json report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["check"], "index");
  EXPECT_EQ(report["findings"][0]["motion_id"], 0);
  EXPECT_THAT(report["findings"][0]["message"].get<std::string>(),
              StartsWith("stored index does not decode: "));
}

TEST_F(CheckCommandTest, IndexFingerprintFieldDisagreeingIsAnError) {
  const std::string copy = Damaged("UPDATE coarse_index SET fingerprint = '0000000000000001'");
  const nlohmann::json report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["message"],
            "stored index content disagrees with its fingerprint");
}

TEST_F(CheckCommandTest, StaleIndexIsAWarningOnly) {
  // A motion removed behind the index's back (raw SQL with cascades): its point stays indexed.
  const std::string copy = Damaged("PRAGMA foreign_keys = ON; DELETE FROM motions WHERE id = 16");
  const nlohmann::json report = CheckJson(copy, kExitOk);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["severity"], "warning");
  EXPECT_EQ(report["findings"][0]["check"], "index");
  EXPECT_EQ(report["findings"][0]["message"],
            "stored index is out of date: it holds 16 points, 0 of the 15 prepared motions "
            "missing (the next query or import updates it)");
  EXPECT_EQ(report["healthy"], true);
}

TEST_F(CheckCommandTest, WindowIndexIsCheckedWhenStored) {
  // Not stored after an import: no finding (the first partial query builds it).
  nlohmann::json report = CheckJson(db_, kExitOk);
  EXPECT_EQ(report["window_index_checked"], false);
  EXPECT_TRUE(report["findings"].empty()) << report.dump();
  // `reindex` builds and saves it.
  const auto reindex = RunCommand(kMocapdb + " reindex " + ShellQuote(db_) + " --json");
  ASSERT_EQ(reindex.exit_code, 0) << reindex.err;
  const nlohmann::json made = nlohmann::json::parse(reindex.out);
  EXPECT_GT(made["window_points"].get<int>(), 16);
  report = CheckJson(db_, kExitOk);
  EXPECT_EQ(report["window_index_checked"], true);
  EXPECT_TRUE(report["findings"].empty()) << report.dump();
  // An import brings the stored window index up to date (one more motion, no stale warning).
  const auto gen = RunCommand(kMocapdb + " demo-data " + ShellQuote(dir_ / "more") + " --takes 2");
  ASSERT_EQ(gen.exit_code, 0) << gen.err;
  fs::path second_take;
  for (const auto& entry : fs::directory_iterator(dir_ / "more")) {
    if (entry.path().stem().string().ends_with("_002")) second_take = entry.path();
  }
  ASSERT_FALSE(second_take.empty());
  const auto imp = RunCommand(kMocapdb + " import " + ShellQuote(db_) + " " +
                              ShellQuote(second_take) + " --json");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const nlohmann::json imported = nlohmann::json::parse(imp.out);
  EXPECT_EQ(imported["index"]["window_source"], "updated");
  EXPECT_GT(imported["index"]["windows"].get<int>(), made["window_points"].get<int>());
  report = CheckJson(db_, kExitOk);
  EXPECT_EQ(report["motions"], 17);
  EXPECT_TRUE(report["findings"].empty()) << report.dump();
  // A damaged scale.
  std::string copy = Damaged(
      "UPDATE window_index SET data = CAST(substr(data, 1, 100) || x'ff' || substr(data, 102) AS "
      "BLOB) "
      "WHERE part = 2");
  report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["check"], "window_index");
  EXPECT_THAT(report["findings"][0]["message"].get<std::string>(),
              StartsWith("stored window index does not decode: window index: scale 1: "));
  // A missing part.
  copy = Damaged("DELETE FROM window_index WHERE part = 6");
  report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["message"],
            "stored window index has 6 parts, its header names 7");
  // A motion removed behind its back: a warning only.
  copy = Damaged("PRAGMA foreign_keys = ON; DELETE FROM motions WHERE id = 17");
  report = CheckJson(copy, kExitOk);
  bool warned = false;
  for (const auto& f : report["findings"]) {
    if (f["check"] != "window_index") continue;
    warned = true;
    EXPECT_EQ(f["severity"], "warning");
    EXPECT_EQ(f["message"],
              "stored window index is out of date: it lists 17 motions, the archive has 16 "
              "prepared (the next partial query updates it)");
  }
  EXPECT_TRUE(warned) << report.dump();
}

TEST_F(CheckCommandTest, UnreadableConfigurationKeyIsAnError) {
  const std::string copy = Damaged("UPDATE configurations SET key = 'search=9|nonsense'");
  const nlohmann::json report = CheckJson(copy, kExitCorruption);
  ASSERT_EQ(report["findings"].size(), 1u) << report.dump();
  EXPECT_EQ(report["findings"][0]["check"], "configuration");
  EXPECT_THAT(report["findings"][0]["message"].get<std::string>(),
              StartsWith("configuration key: "));
}

TEST_F(CheckCommandTest, FilesThatAreNoArchive) {
  const std::string text = dir_ / "notes.txt";
  std::ofstream(text) << "not a database, just some text that is long enough to be read\n";
  const auto foreign = RunCommand(kMocapdb + " check " + ShellQuote(text));
  EXPECT_EQ(foreign.exit_code, kExitCorruption);
  EXPECT_THAT(foreign.err, HasSubstr("not a mocapdb archive"));
  const auto missing = RunCommand(kMocapdb + " check " + ShellQuote(dir_ / "missing.mocapdb"));
  EXPECT_EQ(missing.exit_code, kExitNotFound);
  EXPECT_THAT(missing.err, HasSubstr("no such archive"));
  EXPECT_FALSE(fs::exists(dir_ / "missing.mocapdb")) << "check never creates an archive";
}

}  // namespace
}  // namespace mocapdb::cli
