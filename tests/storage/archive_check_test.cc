// Tests of storage/archive_check.h: a healthy archive has no findings, and each kind of damage,
// made with raw SQL (or raw bytes) on a copy of a healthy archive, is reported with its check
// name, the motion it concerns and what is wrong. The engine-level hooks are stubs here (storage
// tests do not link the engine); tests/cli/check_command_test.cc runs the real ones.
#include "storage/archive_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "storage/archive.h"
#include "storage/content_hash.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::mocapdb::testing::ExecOrFail;
using ::mocapdb::testing::MakeMotion;
using ::mocapdb::testing::ScratchDir;
using ::testing::HasSubstr;

constexpr char kKey[] = "test-configuration";

OpenOptions Create() {
  OpenOptions options;
  options.create_if_missing = true;
  return options;
}

// "error frames 2 walk: <message>" for readable failures.
std::string Describe(const CheckReport& report) {
  std::string out;
  for (const CheckFinding& f : report.findings) {
    out += std::string(CheckSeverityName(f.severity)) + " " + f.check + " " +
           std::to_string(f.motion_id) + " " + f.motion_name + ": " + f.message + "\n";
  }
  return out;
}

class ArchiveCheckTest : public ::testing::Test {
 protected:
  // A healthy archive: motions walk (1), run (2), bow (3) with 4, 5, 6 frames, the current
  // configuration kKey, a prepared row per motion (summary of 3 values) and an index of 3 points.
  void SetUp() override {
    healthy_ = dir_ / "healthy.mocapdb";
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(healthy_, Create()));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Configuration config, archive.SetCurrentConfiguration(kKey));
    const char* names[] = {"walk", "run", "bow"};
    for (int i = 0; i < 3; ++i) {
      Motion motion = MakeMotion(names[i], 4 + i, 1.0f + i);
      motion.labels = {{"content", names[i]}};
      StoredPreparation row;
      row.configuration_id = config.id;
      row.sequences = std::string("sequences of ") + names[i];
      row.summary = {1.0f * i, 2.0f, 3.0f};
      MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(motion, ContentHash(names[i]), row));
      ASSERT_EQ(put.id, i + 1);
    }
    StoredIndex index;
    index.configuration_id = config.id;
    index.fingerprint = 42;
    index.points = 3;
    index.data = "index bytes";
    ASSERT_THAT(archive.SaveIndex(index), ::mocapdb::testing::IsOk());
  }

  // A copy of the healthy archive with `sql` run on it (foreign keys off, so damage is possible).
  std::filesystem::path Damaged(const std::string& sql) {
    const std::filesystem::path copy = dir_ / ("copy" + std::to_string(copies_++) + ".mocapdb");
    std::filesystem::copy_file(healthy_, copy);
    sqlite3* db = nullptr;
    EXPECT_EQ(sqlite3_open(copy.c_str(), &db), SQLITE_OK);
    ExecOrFail(db, "PRAGMA foreign_keys = OFF; " + sql);
    sqlite3_close(db);
    return copy;
  }

  CheckReport Check(const std::filesystem::path& path, const ArchiveCheckOptions& options = {}) {
    OpenOptions open;
    open.read_only = true;
    Result<Archive> archive = Archive::Open(path, open);
    EXPECT_TRUE(archive.ok()) << archive.status().ToString();
    if (!archive.ok()) return {};
    Result<CheckReport> report = CheckArchive(*archive, options);
    EXPECT_TRUE(report.ok()) << report.status().ToString();
    return report.ok() ? *report : CheckReport{};
  }

  // The only finding of the report (fails the test when there is not exactly one).
  CheckFinding Only(const CheckReport& report) {
    EXPECT_EQ(report.findings.size(), 1u) << Describe(report);
    return report.findings.empty() ? CheckFinding{} : report.findings.front();
  }

  ScratchDir dir_;
  std::filesystem::path healthy_;
  int copies_ = 0;
};

TEST_F(ArchiveCheckTest, HealthyArchiveHasNoFindings) {
  const CheckReport report = Check(healthy_);
  EXPECT_TRUE(report.findings.empty()) << Describe(report);
  EXPECT_TRUE(report.healthy());
  EXPECT_EQ(report.motions, 3);
  EXPECT_EQ(report.configuration_key, kKey);
  EXPECT_EQ(report.preparations_checked, 3);
  EXPECT_TRUE(report.index_checked);
  EXPECT_FALSE(report.truncated);
}

TEST_F(ArchiveCheckTest, EmptyArchiveIsHealthy) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir_ / "empty.mocapdb", Create()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CheckReport report, CheckArchive(archive));
  EXPECT_TRUE(report.findings.empty()) << Describe(report);
  EXPECT_EQ(report.motions, 0);
  EXPECT_EQ(report.configuration_id, 0);
  EXPECT_FALSE(report.index_checked);
}

TEST_F(ArchiveCheckTest, HooksSeeEveryRowTheKeyAndTheIndex) {
  ArchiveCheckOptions options;
  std::string key;
  std::vector<std::string> sequences;
  std::vector<int64_t> index_ids;
  options.check_configuration = [&](const Configuration& c) {
    key = c.key;
    return Status::Ok();
  };
  options.check_preparation = [&](const Motion& motion, const StoredPreparation& row) {
    sequences.push_back(motion.name + "=" + row.sequences);
    return Status::Ok();
  };
  options.check_index = [&](const StoredIndex& index, const std::vector<int64_t>& ids,
                            const std::vector<std::vector<float>>& summaries, bool*, std::string*) {
    EXPECT_EQ(index.data, "index bytes");
    EXPECT_EQ(summaries.size(), 3u);
    EXPECT_EQ(summaries[2], (std::vector<float>{2, 2, 3}));
    index_ids = ids;
    return Status::Ok();
  };
  const CheckReport report = Check(healthy_, options);
  EXPECT_TRUE(report.findings.empty()) << Describe(report);
  EXPECT_EQ(key, kKey);
  EXPECT_EQ(sequences, (std::vector<std::string>{"walk=sequences of walk", "run=sequences of run",
                                                 "bow=sequences of bow"}));
  EXPECT_EQ(index_ids, (std::vector<int64_t>{1, 2, 3}));
}

TEST_F(ArchiveCheckTest, TruncatedPositionsBlob) {
  // run: 5 frames x 9 values x 4 bytes = 180.
  const CheckFinding f =
      Only(Check(Damaged("UPDATE frames SET positions = substr(positions, 1, 100) "
                         "WHERE motion_id = 2")));
  EXPECT_EQ(f.severity, CheckSeverity::kError);
  EXPECT_EQ(f.check, "frames");
  EXPECT_EQ(f.motion_id, 2);
  EXPECT_EQ(f.motion_name, "run");
  EXPECT_EQ(f.message, "positions blob has 100 bytes, expected 180");
}

TEST_F(ArchiveCheckTest, ChannelsBlobOfWrongSize) {
  // bow: 6 frames x 9 channels x 4 bytes = 216.
  const CheckFinding f =
      Only(Check(Damaged("UPDATE frames SET channels = CAST(channels || x'00000000' AS BLOB) "
                         "WHERE motion_id = 3")));
  EXPECT_EQ(f.check, "frames");
  EXPECT_EQ(f.motion_id, 3);
  EXPECT_EQ(f.message, "channels blob has 220 bytes, expected 216");
}

TEST_F(ArchiveCheckTest, NanInPositions) {
  // Bytes 4..7 of walk's positions become a float32 NaN (0x7fc00000, little-endian).
  const CheckFinding f = Only(
      Check(Damaged("UPDATE frames SET positions = CAST(substr(positions, 1, 4) || x'0000c07f' || "
                    "substr(positions, 9) AS BLOB) WHERE motion_id = 1")));
  EXPECT_EQ(f.check, "frames");
  EXPECT_EQ(f.motion_id, 1);
  EXPECT_EQ(f.message,
            "positions hold a NaN, but the motion has channels (forward kinematics leaves no "
            "gaps)");
}

// A marker capture (no channels: the positions are the data) keeps its gaps as NaN through
// Put and Load, and they are not damage.
TEST_F(ArchiveCheckTest, GapsOfMarkerDataSurviveTheRoundTripAndAreHealthy) {
  Motion markers = MakeMotion("markers", 5, 2.0f);
  markers.skeleton.joints.resize(2);
  for (Joint& j : markers.skeleton.joints) {
    j.parent = -1;
    j.channels.clear();
    j.end_site = false;
  }
  markers.channels.clear();
  markers.format = "c3d";
  markers.positions = PoseMatrix::Constant(5, 6, 1.5f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  markers.positions(1, 0) = markers.positions(1, 1) = markers.positions(1, 2) = nan;
  markers.positions(4, 5) = nan;
  int64_t id = 0;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(healthy_, {}));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(markers, ContentHash("markers")));
    id = put.id;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, archive.Load(id));
    ASSERT_EQ(back.positions.rows(), 5);
    for (int f = 0; f < 5; ++f) {
      for (int c = 0; c < 6; ++c) {
        EXPECT_EQ(std::isnan(back.positions(f, c)), std::isnan(markers.positions(f, c)))
            << f << "," << c;
        if (!std::isnan(markers.positions(f, c))) {
          EXPECT_EQ(back.positions(f, c), 1.5f);
        }
      }
    }
  }
  const CheckReport report = Check(healthy_);
  EXPECT_TRUE(report.healthy()) << Describe(report);
  for (const CheckFinding& f : report.findings) EXPECT_NE(f.check, "frames") << f.message;
}

TEST_F(ArchiveCheckTest, MissingFramesRow) {
  const CheckFinding f = Only(Check(Damaged("DELETE FROM frames WHERE motion_id = 2")));
  EXPECT_EQ(f.check, "frames");
  EXPECT_EQ(f.motion_id, 2);
  EXPECT_EQ(f.message, "no frames row");
}

TEST_F(ArchiveCheckTest, MalformedContentHash) {
  const CheckFinding f =
      Only(Check(Damaged("UPDATE motions SET content_hash = 'not-a-hash' WHERE id = 3")));
  EXPECT_EQ(f.check, "content_hash");
  EXPECT_EQ(f.motion_id, 3);
  EXPECT_EQ(f.message, "content hash \"not-a-hash\" is not 32 lower-case hex digits");
}

TEST_F(ArchiveCheckTest, MissingSkeletonIsAForeignKeyAndAMotionFinding) {
  const CheckReport report = Check(Damaged("DELETE FROM skeletons"));
  ASSERT_EQ(report.findings.size(), 6u) << Describe(report);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(report.findings[i - 1].check, "foreign_key");
    EXPECT_EQ(report.findings[i - 1].message,
              "table motions: row " + std::to_string(i) + " refers to a missing row of skeletons");
    EXPECT_EQ(report.findings[i + 2].check, "motion");
    EXPECT_EQ(report.findings[i + 2].motion_id, i);
    EXPECT_EQ(report.findings[i + 2].message, "its skeleton row is missing");
  }
}

TEST_F(ArchiveCheckTest, MalformedSkeletonDefinition) {
  const CheckReport report = Check(Damaged("UPDATE skeletons SET definition = '{\"joints\":7}'"));
  ASSERT_EQ(report.findings.size(), 3u) << Describe(report);
  EXPECT_EQ(report.findings[0].check, "motion");
  EXPECT_EQ(report.findings[0].motion_name, "walk");
  EXPECT_FALSE(report.findings[0].message.empty());
}

TEST_F(ArchiveCheckTest, LabelOfAMissingMotionIsAForeignKeyFinding) {
  const CheckFinding f = Only(
      Check(Damaged("INSERT INTO labels (motion_id, key, value) VALUES (99, 'content', 'x')")));
  EXPECT_EQ(f.check, "foreign_key");
  EXPECT_EQ(f.motion_id, 0);
  EXPECT_EQ(f.message, "table labels: a row refers to a missing row of motions");
}

TEST_F(ArchiveCheckTest, DamagedPageIsAnIntegrityFinding) {
  // Zero the root page of the motions_by_name index: SQLite's integrity_check reports it; the
  // tables the check reads are intact.
  const std::filesystem::path copy = Damaged("");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(copy.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db,
                               "SELECT rootpage, (SELECT page_size FROM pragma_page_size) "
                               "FROM sqlite_schema WHERE name = 'motions_by_name'",
                               -1, &stmt, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  const int64_t page = sqlite3_column_int64(stmt, 0);
  const int64_t page_size = sqlite3_column_int64(stmt, 1);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  std::string bytes = ::mocapdb::testing::ReadBytes(copy);
  ASSERT_GE(static_cast<int64_t>(bytes.size()), page * page_size);
  std::memset(bytes.data() + (page - 1) * page_size, 0, static_cast<size_t>(page_size));
  ::mocapdb::testing::WriteBytes(copy, bytes);

  const CheckReport report = Check(copy);
  ASSERT_FALSE(report.findings.empty());
  EXPECT_FALSE(report.healthy());
  EXPECT_EQ(report.findings[0].check, "integrity");
  EXPECT_THAT(report.findings[0].message, HasSubstr("Page " + std::to_string(page) + ": "));
}

TEST_F(ArchiveCheckTest, MissingPreparationIsAWarning) {
  // As after `mocapdb config` without reindex: the motion lacks its row, so the index (3 points)
  // is also older than the 2 stored summaries. Both repair themselves: warnings, still healthy.
  const CheckReport report = Check(Damaged("DELETE FROM prepared WHERE motion_id = 1"));
  ASSERT_EQ(report.findings.size(), 2u) << Describe(report);
  EXPECT_TRUE(report.healthy());
  const CheckFinding& f = report.findings[0];
  EXPECT_EQ(f.severity, CheckSeverity::kWarning);
  EXPECT_EQ(f.check, "preparation");
  EXPECT_EQ(f.motion_id, 1);
  EXPECT_EQ(f.message, "not prepared for the current configuration (mocapdb reindex adds it)");
  EXPECT_EQ(report.findings[1].severity, CheckSeverity::kWarning);
  EXPECT_EQ(report.findings[1].check, "index");
  EXPECT_EQ(report.findings[1].message,
            "stored index holds 3 points, the archive 2 prepared motions (the next query or "
            "import updates it)");
}

// Summaries of different lengths are motions of different rigs: allowed. Storage alone cannot
// tell a rig from damage (the engine-level hook of `mocapdb check` compares the summary with its
// own sequences, tests/cli/check_command_test.cc); what it sees is that the persisted index,
// which holds the largest layout, no longer matches the motions of that layout.
TEST_F(ArchiveCheckTest, SummaryOfAnotherLengthIsAnotherLayout) {
  const CheckReport report =
      Check(Damaged("UPDATE prepared SET summary = zeroblob(8) WHERE motion_id = 2"));
  ASSERT_EQ(report.findings.size(), 1u) << Describe(report);
  EXPECT_EQ(report.findings[0].severity, CheckSeverity::kWarning);
  EXPECT_EQ(report.findings[0].check, "index");
  EXPECT_EQ(report.findings[0].message,
            "stored index holds 3 points, the archive 2 prepared motions (the next query or "
            "import updates it)");
}

TEST_F(ArchiveCheckTest, SummaryBlobNotMadeOfFloats) {
  const CheckReport report =
      Check(Damaged("UPDATE prepared SET summary = zeroblob(7) WHERE motion_id = 3"));
  ASSERT_EQ(report.findings.size(), 2u) << Describe(report);
  const CheckFinding& f = report.findings[0];
  EXPECT_EQ(f.check, "preparation");
  EXPECT_EQ(f.motion_id, 3);
  EXPECT_EQ(f.message, "summary blob has 7 bytes, not a multiple of 4");
  EXPECT_EQ(report.findings[1].check, "index");  // its summary cannot count for the index
  EXPECT_EQ(report.findings[1].severity, CheckSeverity::kWarning);
}

TEST_F(ArchiveCheckTest, NanInSummary) {
  const CheckFinding f = Only(Check(
      Damaged("UPDATE prepared SET summary = x'0000c07f0000803f0000803f' WHERE motion_id = 1")));
  EXPECT_EQ(f.check, "preparation");
  EXPECT_EQ(f.message, "summary holds a NaN or infinite value");
}

TEST_F(ArchiveCheckTest, PreparationHookFailureNamesTheMotion) {
  ArchiveCheckOptions options;
  options.check_preparation = [](const Motion& motion, const StoredPreparation& row) {
    if (row.sequences != "sequences of " + motion.name) {
      return Status::Corruption("", "sequences belong to another motion");
    }
    return Status::Ok();
  };
  const CheckFinding f = Only(Check(
      Damaged(
          "UPDATE prepared SET sequences = CAST('sequences of walk' AS BLOB) WHERE motion_id = 3"),
      options));
  EXPECT_EQ(f.check, "preparation");
  EXPECT_EQ(f.motion_id, 3);
  EXPECT_EQ(f.motion_name, "bow");
  EXPECT_EQ(f.message, "sequences belong to another motion");
}

TEST_F(ArchiveCheckTest, ConfigurationHookFailure) {
  ArchiveCheckOptions options;
  int prepared_calls = 0;
  options.check_configuration = [](const Configuration&) {
    return Status::InvalidArgument("configuration key", "unknown version");
  };
  options.check_preparation = [&](const Motion&, const StoredPreparation&) {
    ++prepared_calls;
    return Status::Ok();
  };
  const CheckFinding f = Only(Check(healthy_, options));
  EXPECT_EQ(f.check, "configuration");
  EXPECT_EQ(f.message, "configuration key: unknown version");
  EXPECT_EQ(prepared_calls, 0) << "rows of an unreadable configuration are not judged";
}

TEST_F(ArchiveCheckTest, IndexWithFewerPointsIsStale) {
  const CheckFinding f = Only(Check(Damaged("UPDATE coarse_index SET points = 2")));
  EXPECT_EQ(f.severity, CheckSeverity::kWarning);
  EXPECT_EQ(f.check, "index");
  EXPECT_EQ(f.message,
            "stored index holds 2 points, the archive 3 prepared motions (the next query or "
            "import updates it)");
}

TEST_F(ArchiveCheckTest, IndexHookErrorAndStaleNote) {
  ArchiveCheckOptions options;
  options.check_index = [](const StoredIndex& index, const std::vector<int64_t>&,
                           const std::vector<std::vector<float>>&, bool* stale, std::string* note) {
    if (index.data != "index bytes") return Status::Corruption("", "stored index does not decode");
    *stale = true;
    *note = "stale for a test";
    return Status::Ok();
  };
  const CheckFinding damaged =
      Only(Check(Damaged("UPDATE coarse_index SET data = x'00'"), options));
  EXPECT_EQ(damaged.severity, CheckSeverity::kError);
  EXPECT_EQ(damaged.check, "index");
  EXPECT_EQ(damaged.message, "stored index does not decode");
  const CheckFinding stale = Only(Check(healthy_, options));
  EXPECT_EQ(stale.severity, CheckSeverity::kWarning);
  EXPECT_EQ(stale.message, "stale for a test");
}

TEST_F(ArchiveCheckTest, MissingIndexIsAWarning) {
  const CheckReport report = Check(Damaged("DELETE FROM coarse_index"));
  const CheckFinding f = Only(report);
  EXPECT_EQ(f.severity, CheckSeverity::kWarning);
  EXPECT_EQ(f.check, "index");
  EXPECT_EQ(f.message, "no stored index (the next query or import builds it)");
  EXPECT_TRUE(report.healthy());
  EXPECT_FALSE(report.index_checked);
}

TEST_F(ArchiveCheckTest, ChangedSourceFileIsAWarningWithVerifySources) {
  const std::filesystem::path source = dir_ / "take.bvh";
  ::mocapdb::testing::WriteBytes(source, "original bytes");
  const std::filesystem::path path = dir_ / "sources.mocapdb";
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
    Motion motion = MakeMotion("take", 3);
    motion.source = source.string();
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(motion, ContentHash("original bytes")));
  }
  ArchiveCheckOptions options;
  options.verify_sources = true;
  EXPECT_TRUE(Check(path, options).findings.empty());
  ::mocapdb::testing::WriteBytes(source, "edited bytes");
  EXPECT_TRUE(Check(path).findings.empty()) << "sources are only read with verify_sources";
  const CheckFinding f = Only(Check(path, options));
  EXPECT_EQ(f.severity, CheckSeverity::kWarning);
  EXPECT_EQ(f.check, "source");
  EXPECT_EQ(f.message, source.string() + " has changed since it was imported");
}

TEST_F(ArchiveCheckTest, FindingsAreCappedAndTheReportSaysSo) {
  ArchiveCheckOptions options;
  options.max_findings = 2;
  const CheckReport report =
      Check(Damaged("UPDATE motions SET content_hash = 'x' || id; DELETE FROM frames"), options);
  EXPECT_EQ(report.findings.size(), 2u);
  EXPECT_TRUE(report.truncated);
  EXPECT_EQ(report.errors(), 2);
  EXPECT_EQ(report.warnings(), 0);
}

}  // namespace
}  // namespace mocapdb
