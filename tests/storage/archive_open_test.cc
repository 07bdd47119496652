// Tests for Archive::Open (storage/archive.h, internal/schema.h): creation, recognition of
// foreign and garbage files (left untouched), schema versions, and the migration of an archive
// made by a frozen copy of the v1 schema.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstring>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using testing::IsOk;
using testing::StatusIs;

OpenOptions Create() {
  OpenOptions options;
  options.create_if_missing = true;
  return options;
}

OpenOptions ReadOnly() {
  OpenOptions options;
  options.read_only = true;
  return options;
}

std::string QueryText(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* stmt = nullptr;
  std::string out;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) return "error";
  if (sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_text(stmt, 0) != nullptr) {
    out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  return out;
}

// A plain connection, as another program would open the file.
struct RawDb {
  explicit RawDb(const std::filesystem::path& path) {
    EXPECT_EQ(sqlite3_open(path.string().c_str(), &db), SQLITE_OK);
  }
  ~RawDb() { sqlite3_close(db); }
  sqlite3* db = nullptr;
};

TEST(ArchiveOpenTest, MissingFileIsNotFoundUnlessCreating) {
  testing::ScratchDir dir;
  const auto path = dir / "new.mocapdb";
  EXPECT_THAT(Archive::Open(path, OpenOptions()),
              StatusIs(StatusCode::kNotFound, path.string() + ": no such archive"));
  OpenOptions both = Create();
  both.read_only = true;
  EXPECT_THAT(Archive::Open(path, both), StatusIs(StatusCode::kNotFound, "no such archive"));
  EXPECT_FALSE(std::filesystem::exists(path));

  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
  EXPECT_EQ(archive.schema_version(), 5);
  EXPECT_EQ(archive.motion_count(), 0);
  EXPECT_EQ(archive.path(), path);
  sqlite3* db = archive.raw_handle();
  EXPECT_EQ(QueryText(db, "SELECT value FROM meta WHERE key = 'format'"), "mocapdb-archive");
  EXPECT_EQ(QueryText(db, "SELECT value FROM meta WHERE key = 'created_by'"), "mocapdb 0.1.0");
  EXPECT_EQ(QueryText(db, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(QueryText(db, "PRAGMA foreign_keys"), "1");
  EXPECT_EQ(QueryText(db, "PRAGMA synchronous"), "1");  // NORMAL
  EXPECT_EQ(QueryText(db,
                      "SELECT group_concat(name, ' ') FROM (SELECT name FROM sqlite_schema "
                      "WHERE type = 'table' AND name NOT LIKE 'sqlite%' ORDER BY name)"),
            "coarse_index configurations frames labels meta motions prepared skeletons "
            "suggested_labels window_index");
  EXPECT_EQ(QueryText(db,
                      "SELECT group_concat(strict, ' ') FROM (SELECT strict FROM "
                      "pragma_table_list WHERE schema = 'main' AND name NOT LIKE 'sqlite%')"),
            "1 1 1 1 1 1 1 1 1 1");
}

TEST(ArchiveOpenTest, ReopenKeepsContent) {
  testing::ScratchDir dir;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", Create()));
    ASSERT_THAT(archive.Put(testing::MakeMotion("a", 3), "ha"), IsOk());
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive again, Archive::Open(dir / "a.mocapdb", OpenOptions()));
  EXPECT_EQ(again.motion_count(), 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(dir / "a.mocapdb", ReadOnly()));
  EXPECT_EQ(reader.schema_version(), 5);
  EXPECT_EQ(reader.motion_count(), 1);
}

TEST(ArchiveOpenTest, ForeignSqliteFileIsRefusedAndUntouched) {
  testing::ScratchDir dir;
  const auto path = dir / "other.db";
  {
    RawDb other(path);
    testing::ExecOrFail(other.db,
                        "CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT);"
                        "INSERT INTO notes (text) VALUES ('hello');");
  }
  const std::string bytes = testing::ReadBytes(path);
  for (const OpenOptions& options : {OpenOptions(), Create(), ReadOnly()}) {
    EXPECT_THAT(Archive::Open(path, options),
                StatusIs(StatusCode::kInvalidArgument, path.string() + ": not a mocapdb archive"));
  }
  EXPECT_EQ(testing::ReadBytes(path), bytes);
  EXPECT_FALSE(std::filesystem::exists(path.string() + "-wal"));
  // A table named meta of someone else's is not enough.
  {
    RawDb other(path);
    testing::ExecOrFail(other.db,
                        "CREATE TABLE meta (key TEXT, value TEXT);"
                        "INSERT INTO meta VALUES ('format', 'other-program');");
  }
  const std::string with_meta = testing::ReadBytes(path);
  EXPECT_THAT(Archive::Open(path, Create()),
              StatusIs(StatusCode::kInvalidArgument, "not a mocapdb archive"));
  EXPECT_EQ(testing::ReadBytes(path), with_meta);
}

TEST(ArchiveOpenTest, GarbageFileIsCorruptionAndUntouched) {
  testing::ScratchDir dir;
  const auto path = dir / "walk.bvh";
  std::string garbage = "HIERARCHY\nROOT Hips\n{\n";
  garbage.resize(8192, 'x');
  testing::WriteBytes(path, garbage);
  for (const OpenOptions& options : {OpenOptions(), Create(), ReadOnly()}) {
    EXPECT_THAT(Archive::Open(path, options),
                StatusIs(StatusCode::kCorruption,
                         path.string() + ": not a mocapdb archive: file is not a database"));
  }
  EXPECT_EQ(testing::ReadBytes(path), garbage);
}

TEST(ArchiveOpenTest, EmptyFileIsInitialisedOnlyWhenCreating) {
  testing::ScratchDir dir;
  const auto path = dir / "empty.mocapdb";
  testing::WriteBytes(path, "");
  EXPECT_THAT(Archive::Open(path, OpenOptions()),
              StatusIs(StatusCode::kInvalidArgument, "not a mocapdb archive (an empty database)"));
  EXPECT_EQ(std::filesystem::file_size(path), 0u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
  EXPECT_EQ(archive.schema_version(), 5);
}

TEST(ArchiveOpenTest, NewerSchemaIsRefused) {
  testing::ScratchDir dir;
  const auto path = dir / "future.mocapdb";
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
    testing::ExecOrFail(archive.raw_handle(), "PRAGMA user_version = 9");
  }
  for (const OpenOptions& options : {OpenOptions(), ReadOnly()}) {
    EXPECT_THAT(Archive::Open(path, options),
                StatusIs(StatusCode::kNotSupported,
                         path.string() + ": archive schema v9 is newer than v5"));
  }
  RawDb raw(path);
  EXPECT_EQ(QueryText(raw.db, "PRAGMA user_version"), "9");
}

TEST(ArchiveOpenTest, SqliteErrorsCarryThePath) {
  testing::ScratchDir dir;
  const auto path = dir / "no_such_folder" / "a.mocapdb";
  EXPECT_THAT(Archive::Open(path, Create()),
              StatusIs(StatusCode::kIOError, path.string() + ": unable to open database file"));
}

TEST(ArchiveOpenTest, WriterWaitingBeyondTimeoutGetsBusy) {
  testing::ScratchDir dir;
  const auto path = dir / "a.mocapdb";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive holder, Archive::Open(path, Create()));
  OpenOptions impatient;
  impatient.busy_timeout_ms = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive other, Archive::Open(path, impatient));
  testing::ExecOrFail(holder.raw_handle(), "BEGIN IMMEDIATE");
  EXPECT_THAT(other.Put(testing::MakeMotion("a", 2), "ha"),
              StatusIs(StatusCode::kBusy, "database is locked"));
  // Readers are not blocked by the writer (WAL).
  EXPECT_EQ(other.motion_count(), 0);
  testing::ExecOrFail(holder.raw_handle(), "ROLLBACK");
  EXPECT_THAT(other.Put(testing::MakeMotion("a", 2), "ha"), IsOk());
}

// --- Migration from v1 -------------------------------------------------------------------------

// A frozen copy of schema v1 exactly as mocapdb 0.1.0 created it. Never edit: it stands for
// archives in the field.
constexpr char kFrozenSchemaV1[] = R"sql(
  CREATE TABLE meta (key TEXT NOT NULL PRIMARY KEY, value TEXT NOT NULL) STRICT;
  CREATE TABLE skeletons (id INTEGER PRIMARY KEY, hash TEXT NOT NULL UNIQUE,
    joint_count INTEGER NOT NULL, channel_count INTEGER NOT NULL, definition TEXT NOT NULL) STRICT;
  CREATE TABLE motions (id INTEGER PRIMARY KEY AUTOINCREMENT, name TEXT NOT NULL,
    source TEXT NOT NULL, format TEXT NOT NULL, content_hash TEXT NOT NULL UNIQUE,
    frame_rate_hz REAL NOT NULL, frame_count INTEGER NOT NULL, joint_count INTEGER NOT NULL,
    channel_count INTEGER NOT NULL, duration_s REAL NOT NULL,
    skeleton_id INTEGER NOT NULL REFERENCES skeletons(id), imported_at TEXT NOT NULL) STRICT;
  CREATE TABLE frames (motion_id INTEGER PRIMARY KEY REFERENCES motions(id) ON DELETE CASCADE,
    positions BLOB NOT NULL, channels BLOB NOT NULL) STRICT;
  CREATE TABLE labels (motion_id INTEGER NOT NULL REFERENCES motions(id) ON DELETE CASCADE,
    key TEXT NOT NULL, value TEXT NOT NULL, PRIMARY KEY (motion_id, key)) STRICT, WITHOUT ROWID;
  INSERT INTO meta (key, value) VALUES ('format', 'mocapdb-archive'),
    ('created_by', 'mocapdb 0.1.0'), ('created_at', '2024-01-01T00:00:00Z');
  PRAGMA journal_mode = WAL;
  PRAGMA user_version = 1;
)sql";

// Little-endian float32 bytes of `values`, as SQL hex.
std::string FloatBlobHex(const std::vector<float>& values) {
  std::string hex = "X'";
  char byte[3];
  for (float v : values) {
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof(bits));
    for (int b = 0; b < 4; ++b) {
      std::snprintf(byte, sizeof(byte), "%02x", (bits >> (8 * b)) & 0xff);
      hex += byte;
    }
  }
  return hex + "'";
}

void MakeV1Archive(const std::filesystem::path& path) {
  RawDb v1(path);
  testing::ExecOrFail(v1.db, kFrozenSchemaV1);
  // One motion: a 2-joint skeleton (root with 3 position channels, an End Site), 2 frames.
  const std::string skeleton =
      R"({"joints":[{"channels":["Xposition","Yposition","Zposition"],"end_site":false,)"
      R"("name":"Hips","offset":[0.0,1.5,0.0],"parent":-1},{"channels":[],"end_site":true,)"
      R"("name":"Hips_End","offset":[0.0,0.25,0.0],"parent":0}],"version":1})";
  testing::ExecOrFail(
      v1.db, "INSERT INTO skeletons VALUES (1, 'skeleton-hash', 2, 3, '" + skeleton +
                 "');"
                 "INSERT INTO motions VALUES (1, 'old_walk', '/old/walk.bvh', 'bvh', 'old-hash', "
                 "30.0, 2, 2, 3, 0.0666666, 1, '2024-01-01T00:00:00Z');"
                 "INSERT INTO frames VALUES (1, " +
                 FloatBlobHex({0, 1.5f, 0, 0, 1.75f, 0, 1, 1.5f, 0, 1, 1.75f, 0}) + ", " +
                 FloatBlobHex({0, 1.5f, 0, 1, 1.5f, 0}) +
                 ");"
                 "INSERT INTO labels VALUES (1, 'content', 'walk'), (1, 'style', 'old');");
}

TEST(ArchiveMigrationTest, ReadOnlyOpenOfV1AsksForAWritableOpen) {
  testing::ScratchDir dir;
  const auto path = dir / "v1.mocapdb";
  MakeV1Archive(path);
  std::string before;
  {
    RawDb raw(path);
    before = testing::DumpArchive(raw.db);
  }
  EXPECT_THAT(
      Archive::Open(path, ReadOnly()),
      StatusIs(StatusCode::kNotSupported,
               path.string() +
                   ": archive schema v1 is older than v5: open it writable once to migrate"));
  RawDb raw(path);
  EXPECT_EQ(testing::DumpArchive(raw.db), before);
}

TEST(ArchiveMigrationTest, V3IsReadAsItIsAndMigratedByAWritableOpen) {
  // v4 only added the window index table: a read-only open of v3 works and finds no window
  // index; a writable open adds the table.
  testing::ScratchDir dir;
  const auto path = dir / "v3.mocapdb";
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(testing::MakeMotion("kept", 3), "k"));
    EXPECT_EQ(put.id, 1);
  }
  {
    RawDb raw(path);
    ASSERT_EQ(sqlite3_exec(raw.db,
                           "DROP TABLE window_index; DROP TABLE suggested_labels; "
                           "PRAGMA user_version = 3",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
  }
  std::string before;
  {
    RawDb raw(path);
    before = testing::DumpArchive(raw.db);
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(path, ReadOnly()));
    EXPECT_EQ(reader.schema_version(), 3);
    EXPECT_EQ(reader.motion_count(), 1);
    EXPECT_THAT(reader.LoadWindowIndexPart(1, 0).status(),
                StatusIs(StatusCode::kNotFound,
                         "no stored window index part 0 for configuration 1 (schema v3)"));
  }
  {
    RawDb raw(path);
    EXPECT_EQ(testing::DumpArchive(raw.db), before);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, OpenOptions()));
  EXPECT_EQ(archive.schema_version(), 5);
  EXPECT_EQ(QueryText(archive.raw_handle(),
                      "SELECT count(*) FROM sqlite_schema WHERE name = 'window_index'"),
            "1");
}

TEST(ArchiveMigrationTest, V4IsReadWithoutSuggestionsAndMigratedByAWritableOpen) {
  // v5 only added the suggested_labels table: a read-only open of v4 reads the given labels and
  // no suggestions; a filter naming suggested_labels fails as for any unknown table.
  testing::ScratchDir dir;
  const auto path = dir / "v4.mocapdb";
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, Create()));
    Motion motion = testing::MakeMotion("kept", 3);
    motion.labels = {{"content", "walk"}};
    ASSERT_THAT(archive.Put(motion, "k"), IsOk());
  }
  {
    RawDb raw(path);
    ASSERT_EQ(sqlite3_exec(raw.db, "DROP TABLE suggested_labels; PRAGMA user_version = 4", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(path, ReadOnly()));
    EXPECT_EQ(reader.schema_version(), 4);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> infos, reader.List("content = 'walk'"));
    ASSERT_EQ(infos.size(), 1u);
    EXPECT_EQ(infos[0].labels, (Labels{{"content", "walk"}}));
    EXPECT_TRUE(infos[0].suggested.empty());
    EXPECT_THAT(reader.ListIds("id IN (SELECT motion_id FROM suggested_labels)").status(),
                StatusIs(StatusCode::kInvalidArgument, "--where: no such table: suggested_labels"));
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, OpenOptions()));
  EXPECT_EQ(archive.schema_version(), 5);
  LabelSuggestion row;
  row.motion_id = 1;
  row.key = "style";
  row.label.value = "happy";
  row.label.confidence = 0.5;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const int64_t stored, archive.PutSuggestedLabels({row}));
  EXPECT_EQ(stored, 1);
}

TEST(ArchiveMigrationTest, WritableOpenMigratesV1AndKeepsItsMotions) {
  testing::ScratchDir dir;
  const auto path = dir / "v1.mocapdb";
  MakeV1Archive(path);
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, OpenOptions()));
    EXPECT_EQ(archive.schema_version(), 5);
    EXPECT_EQ(QueryText(archive.raw_handle(),
                        "SELECT group_concat(name, ' ') FROM (SELECT name FROM sqlite_schema "
                        "WHERE type = 'index' AND name NOT LIKE 'sqlite%' ORDER BY name)"),
              "labels_by_key_value motions_by_name motions_by_skeleton motions_by_source "
              "prepared_by_motion suggested_labels_by_key_value");
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, archive.Load(1));
    EXPECT_EQ(motion.name, "old_walk");
    EXPECT_EQ(motion.source, "/old/walk.bvh");
    ASSERT_EQ(motion.skeleton.joint_count(), 2);
    EXPECT_EQ(motion.skeleton.joints[1].name, "Hips_End");
    EXPECT_TRUE(motion.skeleton.joints[1].end_site);
    EXPECT_EQ(motion.skeleton.joints[1].offset[1], 0.25);
    ASSERT_EQ(motion.positions.rows(), 2);
    EXPECT_EQ(motion.positions(1, 3), 1.0f);
    EXPECT_EQ(motion.positions(1, 4), 1.75f);
    EXPECT_EQ(motion.channels, (std::vector<double>{0, 1.5, 0, 1, 1.5, 0}));
    EXPECT_EQ(motion.labels, (Labels{{"content", "walk"}, {"style", "old"}}));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> ids, archive.ListIds("style = 'old'"));
    EXPECT_THAT(ids, ElementsAre(1));
    // New writes work on the migrated archive, and ids continue after the old ones.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(testing::MakeMotion("new", 2), "n"));
    EXPECT_EQ(put.id, 2);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(path, ReadOnly()));
  EXPECT_EQ(reader.schema_version(), 5);
  EXPECT_EQ(reader.motion_count(), 2);
}

}  // namespace
}  // namespace mocapdb
