// Shared helpers of the storage tests: a temporary folder per test, small hand-built Motions
// (no importer needed) and a dump of every table of an archive, to check that a failed write
// left the content exactly as it was.
#ifndef MOCAPDB_TESTS_STORAGE_ARCHIVE_TEST_UTIL_H_
#define MOCAPDB_TESTS_STORAGE_ARCHIVE_TEST_UTIL_H_

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "model/motion.h"
#include "storage/archive.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::testing {

// A fresh folder under the test temp dir, removed with everything in it at destruction.
class ScratchDir {
 public:
  ScratchDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("mocapdb_storage_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// A 3-joint skeleton: Hips (root, 6 channels), Chest (3 rotations), Chest_End (End Site).
// `chest_height` changes the Chest offset, giving a different skeleton.
inline Skeleton MakeSkeleton(double chest_height = 10.25) {
  Skeleton skeleton;
  skeleton.joints.push_back(
      {"Hips",
       -1,
       {0, 90.5, 0},
       {ChannelType::kXPosition, ChannelType::kYPosition, ChannelType::kZPosition,
        ChannelType::kZRotation, ChannelType::kXRotation, ChannelType::kYRotation},
       false});
  skeleton.joints.push_back(
      {"Chest",
       0,
       {0.1, chest_height, -0.3},
       {ChannelType::kZRotation, ChannelType::kYRotation, ChannelType::kXRotation},
       false});
  skeleton.joints.push_back({"Chest_End", 1, {0, 1.0 / 3.0, 0}, {}, true});
  return skeleton;
}

// A motion of `frames` frames whose values all derive from `base`: position (f, c) is
// base + f + c / 100 and channel (f, c) is base + f / 3 + c / 7 (not float-representable, so the
// float32 narrowing shows).
inline Motion MakeMotion(const std::string& name, int frames, float base = 1.0f,
                         double chest_height = 10.25) {
  Motion motion;
  motion.name = name;
  motion.source = "/captures/" + name + ".bvh";
  motion.format = "bvh";
  motion.skeleton = MakeSkeleton(chest_height);
  motion.frame_rate_hz = 30;
  motion.frame_count = frames;
  const int cols = 3 * motion.skeleton.joint_count();
  motion.positions.resize(frames, cols);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < cols; ++c) motion.positions(f, c) = base + f + c / 100.0f;
  }
  const int channels = motion.skeleton.channel_count();
  motion.channels.resize(static_cast<size_t>(frames) * channels);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      motion.channels[static_cast<size_t>(f) * channels + c] = base + f / 3.0 + c / 7.0;
    }
  }
  return motion;
}

// Every row of every table (sorted), the schema and user_version, as text: equal dumps mean
// equal content. Blobs print as hex.
inline std::string DumpArchive(sqlite3* db) {
  std::string out;
  const auto query = [&](const std::string& sql) {
    std::vector<std::string> rows;
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
      return rows;
    }
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      std::string row;
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        row += c == 0 ? "" : " | ";
        if (sqlite3_column_type(stmt, c) == SQLITE_BLOB) {
          const auto* bytes = static_cast<const unsigned char*>(sqlite3_column_blob(stmt, c));
          char hex[3];
          for (int i = 0; i < sqlite3_column_bytes(stmt, c); ++i) {
            std::snprintf(hex, sizeof(hex), "%02x", bytes[i]);
            row += hex;
          }
        } else if (sqlite3_column_type(stmt, c) == SQLITE_NULL) {
          row += "NULL";
        } else {
          const auto* text = sqlite3_column_text(stmt, c);
          row += reinterpret_cast<const char*>(text);
        }
      }
      rows.push_back(row);
    }
    sqlite3_finalize(stmt);
    std::sort(rows.begin(), rows.end());
    return rows;
  };
  for (const std::string& row : query("PRAGMA user_version")) out += "user_version " + row + "\n";
  for (const std::string& row : query("SELECT type, name, sql FROM sqlite_schema")) {
    out += "schema " + row + "\n";
  }
  for (const std::string& table :
       query("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name")) {
    for (const std::string& row : query("SELECT * FROM \"" + table + "\"")) {
      out += table + ": " + row + "\n";
    }
  }
  return out;
}

inline int64_t CountRows(sqlite3* db, const std::string& table) {
  sqlite3_stmt* stmt = nullptr;
  const std::string sql = "SELECT count(*) FROM " + table;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) return -1;
  int64_t n = sqlite3_step(stmt) == SQLITE_ROW ? sqlite3_column_int64(stmt, 0) : -1;
  sqlite3_finalize(stmt);
  return n;
}

// Runs SQL on a connection, failing the test on error.
inline void ExecOrFail(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << (error ? error : "?");
  }
  sqlite3_free(error);
}

// DumpArchive for either backend: on PostgreSQL every row of every table of schema mocapdb
// (sorted, as text) and the schema's columns.
inline std::string DumpAny(const TestArchive& where, const Archive& archive) {
  if (archive.kind() == ArchiveKind::kSqlite) return DumpArchive(archive.raw_handle());
  std::string out;
  for (const std::string& column :
       where.Sql("SELECT table_name || '.' || column_name || ' ' || data_type FROM "
                 "information_schema.columns WHERE table_schema = 'mocapdb' ORDER BY 1")) {
    out += "column " + column + "\n";
  }
  for (const std::string& table : where.Sql("SELECT tablename FROM pg_tables WHERE schemaname = "
                                            "'mocapdb' ORDER BY 1")) {
    for (const std::string& row :
         where.Sql("SELECT t::text FROM mocapdb." + table + " AS t ORDER BY 1")) {
      out += table + ": " + row + "\n";
    }
  }
  return out;
}

// CountRows for either backend.
inline int64_t CountAny(const TestArchive& where, const Archive& archive,
                        const std::string& table) {
  if (archive.kind() == ArchiveKind::kSqlite) return CountRows(archive.raw_handle(), table);
  const std::vector<std::string> rows = where.Sql("SELECT count(*) FROM mocapdb." + table);
  return rows.size() == 1 ? std::stoll(rows[0]) : -1;
}

// A fixture for suites parametrised over both backends: store_ is the test's archive location
// (a PostgreSQL case is skipped, or under CI failed, without a cluster).
class BothBackendsTest : public ::testing::TestWithParam<ArchiveKind> {
 protected:
  void SetUp() override { MOCAPDB_REQUIRE_TEST_ARCHIVE(store_); }
  Archive OpenNew() {
    OpenOptions options;
    options.create_if_missing = true;
    Result<Archive> archive = Archive::Open(store_.location(), options);
    EXPECT_TRUE(archive.ok()) << archive.status().ToString();
    return std::move(archive).value();
  }
  std::string Dump(const Archive& archive) const { return DumpAny(store_, archive); }
  int64_t Count(const Archive& archive, const std::string& table) const {
    return CountAny(store_, archive, table);
  }
  TestArchive store_{GetParam()};
};

inline std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_STORAGE_ARCHIVE_TEST_UTIL_H_
