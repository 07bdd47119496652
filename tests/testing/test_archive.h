// File: tests/testing/test_archive.h
//
// Where a test's archive lives, for suites parametrised over both storage backends
// (INSTANTIATE_TEST_SUITE_P(..., BothBackends(), BackendName)): a file in a fresh folder for
// SQLite, a fresh database on the tests' own PostgreSQL cluster for PostgreSQL (a real server:
// scripts/test_postgres.sh started by the CTest fixture "postgres", its conninfo in the
// environment variable MOCAPDB_TEST_POSTGRES). The database is dropped at destruction.
// Without MOCAPDB_TEST_POSTGRES a developer's run skips the PostgreSQL cases; under CI
// (RunningUnderCi) they fail: CI never reports a pass for a test that did not run. Test-only.
#ifndef MOCAPDB_TESTS_TESTING_TEST_ARCHIVE_H_
#define MOCAPDB_TESTS_TESTING_TEST_ARCHIVE_H_

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "storage/archive.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::testing {

inline ::testing::internal::ParamGenerator<ArchiveKind> BothBackends() {
  return ::testing::Values(ArchiveKind::kSqlite, ArchiveKind::kPostgres);
}

inline std::string BackendName(const ::testing::TestParamInfo<ArchiveKind>& info) {
  return info.param == ArchiveKind::kSqlite ? "Sqlite" : "Postgres";
}

// The admin conninfo of the tests' cluster, or "" when none is configured.
inline std::string TestPostgresAdmin() {
  const char* admin = std::getenv("MOCAPDB_TEST_POSTGRES");
  return admin != nullptr ? admin : "";
}

// Replaces the database name of a "postgresql:///NAME?query" URI.
inline std::string WithDatabase(const std::string& uri, const std::string& name) {
  const size_t start = uri.find(":///");
  const size_t query = uri.find('?');
  if (start == std::string::npos) return uri + " dbname=" + name;
  return uri.substr(0, start + 4) + name + (query == std::string::npos ? "" : uri.substr(query));
}

// Runs `sql` on `conninfo`; the first column of every row as text. ADD_FAILURE on error.
inline std::vector<std::string> PgQuery(const std::string& conninfo, const std::string& sql) {
  std::vector<std::string> rows;
  std::unique_ptr<PGconn, void (*)(PGconn*)> conn(PQconnectdb(conninfo.c_str()), PQfinish);
  if (PQstatus(conn.get()) != CONNECTION_OK) {
    ADD_FAILURE() << conninfo << ": " << PQerrorMessage(conn.get());
    return rows;
  }
  PQsetNoticeProcessor(
      conn.get(), [](void*, const char*) {}, nullptr);
  std::unique_ptr<PGresult, void (*)(PGresult*)> result(PQexec(conn.get(), sql.c_str()), PQclear);
  const ExecStatusType status = PQresultStatus(result.get());
  if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) {
    ADD_FAILURE() << sql << ": " << PQerrorMessage(conn.get());
    return rows;
  }
  for (int r = 0; r < PQntuples(result.get()); ++r) {
    rows.push_back(PQnfields(result.get()) > 0 ? PQgetvalue(result.get(), r, 0) : "");
  }
  return rows;
}

// One test's archive location. Check ready() (or use MOCAPDB_REQUIRE_TEST_ARCHIVE) first.
class TestArchive {
 public:
  explicit TestArchive(ArchiveKind kind) : kind_(kind) {
    static std::atomic<int> counter{0};
    const int n = counter++;
    const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(n);
    if (kind == ArchiveKind::kSqlite) {
      folder_ = std::filesystem::path(::testing::TempDir()) / ("mocapdb_archive_" + tag);
      std::filesystem::remove_all(folder_);
      std::filesystem::create_directories(folder_);
      location_ = (folder_ / "archive.mocapdb").string();
      return;
    }
    admin_ = TestPostgresAdmin();
    if (admin_.empty()) return;
    database_ = "mocapdb_test_" + tag;
    PgQuery(admin_, "DROP DATABASE IF EXISTS " + database_ + " WITH (FORCE)");
    PgQuery(admin_, "CREATE DATABASE " + database_);
    location_ = WithDatabase(admin_, database_);
  }
  ~TestArchive() {
    if (!folder_.empty()) {
      std::error_code ignored;
      std::filesystem::remove_all(folder_, ignored);
    }
    if (!database_.empty())
      PgQuery(admin_, "DROP DATABASE IF EXISTS " + database_ + " WITH (FORCE)");
  }
  TestArchive(const TestArchive&) = delete;
  TestArchive& operator=(const TestArchive&) = delete;

  bool ready() const { return !location_.empty(); }
  ArchiveKind kind() const { return kind_; }
  // What Archive::Open and the CLI take: a file path or a PostgreSQL URI.
  const std::string& location() const { return location_; }
  // A scratch folder beside the archive (SQLite only; PostgreSQL tests make their own).
  const std::filesystem::path& folder() const { return folder_; }
  // Runs SQL on the PostgreSQL database as the cluster's superuser (first column as text).
  std::vector<std::string> Sql(const std::string& sql) const { return PgQuery(location_, sql); }

 private:
  ArchiveKind kind_;
  std::filesystem::path folder_;
  std::string admin_;
  std::string database_;
  std::string location_;
};

}  // namespace mocapdb::testing

// Skips the test when `archive` (a TestArchive) has no location (no PostgreSQL cluster
// configured); under CI fails it instead. Returns from the enclosing function.
#define MOCAPDB_REQUIRE_TEST_ARCHIVE(archive)                                                  \
  do {                                                                                         \
    if (!(archive).ready()) {                                                                  \
      if (::mocapdb::testing::RunningUnderCi()) {                                              \
        FAIL() << "MOCAPDB_TEST_POSTGRES is not set (CI=true: the PostgreSQL tests must run)"; \
      }                                                                                        \
      GTEST_SKIP() << "MOCAPDB_TEST_POSTGRES is not set: no PostgreSQL cluster for this test"; \
    }                                                                                          \
  } while (false)

#endif  // MOCAPDB_TESTS_TESTING_TEST_ARCHIVE_H_
