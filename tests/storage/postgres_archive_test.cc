// Tests of what the PostgreSQL archive adds to the contract both backends share (the shared
// contract is tested once for both by the parametrised suites): connection errors naming the
// server and never the password, a database without the archive's schema, a foreign or newer
// schema, read-only sessions, several writers at once (one stored copy of the same bytes, no
// lost motion), the server's roles, and Busy on a held lock. Real server: the tests' cluster
// (tests/testing/test_archive.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <atomic>
#include <set>
#include <thread>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::HasSubstr;
using testing::IsOk;
using ::testing::Not;
using testing::StatusIs;

class PostgresArchiveTest : public ::testing::Test {
 protected:
  void SetUp() override { MOCAPDB_REQUIRE_TEST_ARCHIVE(store_); }

  Result<Archive> Open(bool create, bool read_only = false, int busy_ms = 5000) {
    OpenOptions options;
    options.create_if_missing = create;
    options.read_only = read_only;
    options.busy_timeout_ms = busy_ms;
    return Archive::Open(store_.location(), options);
  }

  testing::TestArchive store_{ArchiveKind::kPostgres};
};

TEST(PostgresLocationTest, UrisAndKeywordStringsAreServersEverythingElseIsAPath) {
  EXPECT_TRUE(IsPostgresLocation("postgresql://alice@db:5432/mocap"));
  EXPECT_TRUE(IsPostgresLocation("postgres://db/mocap"));
  EXPECT_TRUE(IsPostgresLocation("service=team"));
  EXPECT_TRUE(IsPostgresLocation("host=db port=5433 dbname=mocap"));
  EXPECT_TRUE(IsPostgresLocation("dbname = mocap"));
  EXPECT_FALSE(IsPostgresLocation("archive.mocapdb"));
  EXPECT_FALSE(IsPostgresLocation("/data/postgres/a.mocapdb"));
  EXPECT_FALSE(IsPostgresLocation("take=2.mocapdb"));  // no libpq keyword "take"
  EXPECT_FALSE(IsPostgresLocation("./a=b.mocapdb"));
  EXPECT_FALSE(IsPostgresLocation("=x"));
  EXPECT_FALSE(IsPostgresLocation(""));
}

TEST(PostgresLocationTest, DisplayNamesNeverShowThePassword) {
  EXPECT_EQ(ArchiveDisplayName("/data/a.mocapdb"), "/data/a.mocapdb");
  EXPECT_EQ(ArchiveDisplayName("postgresql://alice:s3cret@db.studio:5433/mocap"),
            "postgresql://alice@db.studio:5433/mocap");
  EXPECT_EQ(ArchiveDisplayName("host=db password=s3cret dbname=mocap user=bob"),
            "postgresql://bob@db/mocap");
  EXPECT_EQ(ArchiveDisplayName("postgresql:///mocap?host=/run/pg&password=s3cret"),
            "postgresql:///run/pg/mocap");
  // Several hosts: each with its own port, or the one port given for all.
  EXPECT_EQ(ArchiveDisplayName("postgresql://u:pw@127.0.0.1:5441,127.0.0.1:5442/mocap"
                               "?target_session_attrs=prefer-standby"),
            "postgresql://u@127.0.0.1:5441,127.0.0.1:5442/mocap");
  EXPECT_EQ(ArchiveDisplayName("host=standby,primary port=5433 dbname=mocap password=pw"),
            "postgresql://standby:5433,primary:5433/mocap");
  EXPECT_EQ(ArchiveDisplayName("host=a,b dbname=mocap"), "postgresql://a,b/mocap");
}

TEST(PostgresOpenTest, ServerThatIsDownIsAnIOErrorNamingItAndNeverThePassword) {
  OpenOptions options;
  options.create_if_missing = true;
  Result<Archive> archive = Archive::Open(
      "postgresql://alice:s3cret@/mocap?host=/nonexistent-mocapdb-socket&port=5999", options);
  ASSERT_THAT(archive.status(), StatusIs(StatusCode::kIOError, "could not connect"));
  EXPECT_THAT(archive.status().ToString(), HasSubstr("/nonexistent-mocapdb-socket"));
  EXPECT_THAT(archive.status().ToString(), HasSubstr("alice@"));
  EXPECT_THAT(archive.status().ToString(), Not(HasSubstr("s3cret")));
}

TEST_F(PostgresArchiveTest, DatabaseWithoutTheSchemaIsNotFoundAndUntouched) {
  EXPECT_THAT(Open(/*create=*/false).status(),
              StatusIs(StatusCode::kNotFound,
                       "no such archive (the database has no schema "
                       "mocapdb"));
  EXPECT_THAT(Open(false, /*read_only=*/true).status(),
              StatusIs(StatusCode::kNotFound, "no such archive"));
  EXPECT_THAT(store_.Sql("SELECT count(*) FROM pg_namespace WHERE nspname = 'mocapdb'"),
              ::testing::ElementsAre("0"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Open(true));
  EXPECT_EQ(archive.kind(), ArchiveKind::kPostgres);
  EXPECT_EQ(archive.schema_version(), 5);
  EXPECT_EQ(archive.raw_handle(), nullptr);
  EXPECT_THAT(archive.path().string(), HasSubstr("postgresql://postgres@"));
  // Opening again (another client) finds it, and migrating twice is harmless.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive again, Open(false));
  EXPECT_EQ(again.schema_version(), 5);
}

TEST_F(PostgresArchiveTest, ForeignAndNewerSchemasAreRefused) {
  store_.Sql(
      "CREATE SCHEMA mocapdb; CREATE TABLE mocapdb.meta (key text, value text); "
      "INSERT INTO mocapdb.meta VALUES ('format', 'someone-else')");
  EXPECT_THAT(Open(true).status(), StatusIs(StatusCode::kInvalidArgument, "not a mocapdb archive"));
  store_.Sql(
      "UPDATE mocapdb.meta SET value = 'mocapdb-archive'; "
      "INSERT INTO mocapdb.meta VALUES ('schema_version', '99')");
  EXPECT_THAT(Open(true).status(),
              StatusIs(StatusCode::kNotSupported, "archive schema v99 is newer than v5"));
}

TEST_F(PostgresArchiveTest, ReadOnlySessionCannotWriteEvenThroughItsConnection) {
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive writer, Open(true));
    ASSERT_THAT(writer.Put(testing::MakeMotion("a", 3), "ha"), IsOk());
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Open(false, /*read_only=*/true));
  const std::string before = testing::DumpAny(store_, archive);
  EXPECT_THAT(archive.Put(testing::MakeMotion("b", 3), "hb").status(),
              StatusIs(StatusCode::kNotSupported, "read-only"));
  EXPECT_THAT(archive.Remove({1}), StatusIs(StatusCode::kNotSupported, "read-only"));
  PGresult* r =
      PQexec(static_cast<PGconn*>(archive.postgres_handle()), "DELETE FROM mocapdb.motions");
  EXPECT_EQ(PQresultStatus(r), PGRES_FATAL_ERROR);
  EXPECT_THAT(PQresultErrorMessage(r), HasSubstr("read-only transaction"));
  PQclear(r);
  EXPECT_EQ(testing::DumpAny(store_, archive), before);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(1));
  EXPECT_EQ(loaded.name, "a");
}

// Eight clients store the same bytes at the same moment: the UNIQUE constraint, not a check
// then insert, decides: one insert, seven skips naming it, one row.
TEST_F(PostgresArchiveTest, SameBytesFromManyClientsAtOnceAreStoredOnce) {
  { ASSERT_THAT(Open(true), IsOk()); }
  constexpr int kClients = 8;
  std::vector<Archive> archives;
  for (int i = 0; i < kClients; ++i) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive a, Open(false));
    archives.push_back(std::move(a));
  }
  std::atomic<int> ready{0};
  std::vector<Result<PutResult>> results(kClients, Status::Internal("", "not run"));
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      Motion motion = testing::MakeMotion("same_" + std::to_string(i), 40);
      motion.source = "/machine" + std::to_string(i) + "/same.bvh";
      ++ready;
      while (ready < kClients) std::this_thread::yield();
      results[i] = archives[i].Put(motion, "one-hash");
    });
  }
  for (std::thread& t : threads) t.join();
  int inserted = 0;
  int64_t id = 0;
  for (const Result<PutResult>& r : results) {
    ASSERT_THAT(r, IsOk());
    if (r->kind == PutKind::kInserted) {
      ++inserted;
      id = r->id;
    }
  }
  EXPECT_EQ(inserted, 1);
  for (const Result<PutResult>& r : results) {
    EXPECT_EQ(r->id, id);
    if (r->kind == PutKind::kSkipped) {
      EXPECT_THAT(r->note, HasSubstr("same content as motion"));
    }
  }
  EXPECT_EQ(testing::CountAny(store_, archives[0], "motions"), 1);
  EXPECT_EQ(testing::CountAny(store_, archives[0], "frames"), 1);
}

TEST_F(PostgresArchiveTest, ConcurrentWritersLoseNothing) {
  { ASSERT_THAT(Open(true), IsOk()); }
  constexpr int kClients = 4;
  constexpr int kEach = 15;
  std::vector<std::thread> threads;
  std::vector<std::vector<int64_t>> ids(kClients);
  std::atomic<int> failures{0};
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      Result<Archive> archive = Open(false);
      if (!archive.ok()) {
        ++failures;
        return;
      }
      for (int i = 0; i < kEach; ++i) {
        const std::string name = "m" + std::to_string(c) + "_" + std::to_string(i);
        Result<PutResult> put = archive->Put(testing::MakeMotion(name, 5, c * 100.0f + i), name);
        if (!put.ok() || put->kind != PutKind::kInserted) {
          ++failures;
          continue;
        }
        ids[c].push_back(put->id);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures, 0);
  std::set<int64_t> all;
  for (const auto& each : ids) all.insert(each.begin(), each.end());
  EXPECT_EQ(all.size(), static_cast<size_t>(kClients * kEach));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Open(false, true));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> listed, archive.ListIds(""));
  EXPECT_EQ(std::set<int64_t>(listed.begin(), listed.end()), all);
}

// A reader role lists and loads but cannot import or remove; a writer role can; neither is a
// superuser. The grants are the README's.
TEST_F(PostgresArchiveTest, RolesDecideWhoWrites) {
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive owner, Open(true));
    ASSERT_THAT(owner.Put(testing::MakeMotion("a", 3), "ha"), IsOk());
  }
  const std::string tag = std::to_string(::getpid());
  const std::string reader = "mocapdb_reader_" + tag;
  const std::string writer = "mocapdb_writer_" + tag;
  store_.Sql("DROP ROLE IF EXISTS " + reader + "; DROP ROLE IF EXISTS " + writer + ";" +
             "CREATE ROLE " + reader + " LOGIN; CREATE ROLE " + writer + " LOGIN;" +
             "GRANT USAGE ON SCHEMA mocapdb TO " + reader + ", " + writer + ";" +
             "GRANT SELECT ON ALL TABLES IN SCHEMA mocapdb TO " + reader + ";" +
             "GRANT SELECT, INSERT, UPDATE, DELETE ON ALL TABLES IN SCHEMA mocapdb TO " + writer +
             ";");
  OpenOptions options;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive as_reader,
                                 Archive::Open(store_.location() + "&user=" + reader, options));
    const std::string before = testing::DumpAny(store_, as_reader);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> listed, as_reader.List(""));
    EXPECT_EQ(listed.size(), 1u);
    EXPECT_THAT(as_reader.Load(1), IsOk());
    EXPECT_THAT(as_reader.Put(testing::MakeMotion("b", 3), "hb").status(),
                StatusIs(StatusCode::kNotSupported, "permission denied for table"));
    EXPECT_THAT(as_reader.Remove({1}),
                StatusIs(StatusCode::kNotSupported, "permission denied for table motions"));
    EXPECT_EQ(testing::DumpAny(store_, as_reader), before);
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive as_writer,
                                 Archive::Open(store_.location() + "&user=" + writer, options));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, as_writer.Put(testing::MakeMotion("b", 3), "hb"));
    EXPECT_EQ(put.kind, PutKind::kInserted);
    EXPECT_THAT(as_writer.Remove({put.id}), IsOk());
  }
  store_.Sql("DROP OWNED BY " + reader + ", " + writer + "; DROP ROLE " + reader + "; DROP ROLE " +
             writer);
}

TEST_F(PostgresArchiveTest, WriterWaitingBeyondTheTimeoutGetsBusyAndWritesNothing) {
  { ASSERT_THAT(Open(true), IsOk()); }
  PGconn* holder = PQconnectdb(store_.location().c_str());
  ASSERT_EQ(PQstatus(holder), CONNECTION_OK);
  PQclear(PQexec(holder, "BEGIN; LOCK TABLE mocapdb.motions IN EXCLUSIVE MODE"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Open(false, false, /*busy_ms=*/200));
  EXPECT_THAT(archive.Put(testing::MakeMotion("a", 3), "ha").status(),
              StatusIs(StatusCode::kBusy, "lock"));
  PQclear(PQexec(holder, "ROLLBACK"));
  PQfinish(holder);
  EXPECT_EQ(testing::CountAny(store_, archive, "motions"), 0);
  EXPECT_THAT(archive.Put(testing::MakeMotion("a", 3), "ha"), IsOk());
}

}  // namespace
}  // namespace mocapdb
