// The same commands against both storage backends: the 174 Bandai clips imported into a SQLite
// file and into a PostgreSQL database (the tests' own cluster), then import, list, info, config,
// query, export, rm, check and sql run on each, with the same output, the same JSON and the same
// exit statuses; the PostgreSQL archive's query ranks and scores equal the SQLite archive's.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/exit_codes.h"
#include "storage/archive.h"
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

nlohmann::json Json(const std::string& command) {
  const auto r = RunCommand(command);
  EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.err;
  if (r.exit_code != 0) return nlohmann::json();
  return nlohmann::json::parse(r.out);
}

// What a query answers, without its timings: (rank, motion_id, name, score, raw_score) per hit.
nlohmann::json Hits(const nlohmann::json& query) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& hit : query["results"]) {
    out.push_back({hit["rank"], hit["motion_id"], hit["name"], hit["score"], hit["raw_score"]});
  }
  return out;
}

// list --json without the fields that depend on when and from where the import ran.
nlohmann::json Listing(const nlohmann::json& list) {
  nlohmann::json out = list;
  for (auto& m : out) {
    m.erase("imported_at");
    m.erase("source");
  }
  return out;
}

class BackendsEndToEndTest : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    MOCAPDB_REQUIRE_TEST_ARCHIVE(postgres_);
  }
  TestArchive sqlite_{ArchiveKind::kSqlite};
  TestArchive postgres_{ArchiveKind::kPostgres};
};

TEST_F(BackendsEndToEndTest, EveryCommandAnswersTheSameOnBothBackends) {
  const std::string pattern = " --labels '{dataset}_{content}_{style}_{take}'";
  std::vector<nlohmann::json> lists, walks, queries, dtw_queries, infos;
  for (const TestArchive* store : {&sqlite_, &postgres_}) {
    const std::string db = Q(store->location());
    SCOPED_TRACE(store->location());
    const nlohmann::json imported =
        Json(kMocapdb + " import " + db + " " + Q(kBandai) + pattern + " --json -q");
    EXPECT_EQ(imported["inserted"], 174);
    EXPECT_EQ(imported["failed"], 0);
    const nlohmann::json again = Json(kMocapdb + " import " + db + " " + Q(kBandai) + " --json -q");
    EXPECT_EQ(again["skipped"], 174);
    lists.push_back(Listing(Json(kMocapdb + " list " + db + " --json")));
    walks.push_back(Listing(
        Json(kMocapdb + " list " + db + " --json --where \"content = 'walk' AND frames > 100\"")));
    infos.push_back(Json(kMocapdb + " info " + db + " 7 --json"));
    queries.push_back(Hits(Json(kMocapdb + " query " + db + " --id 1 -k 10 --json")));
    dtw_queries.push_back(
        Hits(Json(kMocapdb + " query " + db + " --id 12 -k 5 --measure dtw --exact --json")));
    const nlohmann::json config = Json(kMocapdb + " config " + db + " --json");
    EXPECT_EQ(config["motions"], 174) << config.dump();
    EXPECT_TRUE(config["configuration"].contains("key")) << config.dump();
    const nlohmann::json reindexed = Json(kMocapdb + " reindex " + db + " --json");
    EXPECT_FALSE(reindexed.is_null());
    const std::string png = (std::filesystem::temp_directory_path() /
                             ("mocapdb_backends_" + std::to_string(::getpid()) + ".png"))
                                .string();
    const auto rendered =
        RunCommand(kMocapdb + " render " + db + " --query 2 --match 3 -o " + Q(png));
    EXPECT_EQ(rendered.exit_code, 0) << rendered.err;
    EXPECT_GT(std::filesystem::exists(png) ? std::filesystem::file_size(png) : 0, 1000u);
    std::filesystem::remove(png);

    const auto bad_where = RunCommand(kMocapdb + " list " + db + " --where 'contnt = 1'");
    EXPECT_EQ(bad_where.exit_code, kExitInvalidArgument) << bad_where.err;
    EXPECT_NE(bad_where.err.find("--where"), std::string::npos) << bad_where.err;
    const auto missing = RunCommand(kMocapdb + " info " + db + " 9999");
    EXPECT_EQ(missing.exit_code, kExitNotFound) << missing.err;

    const std::string bvh = (std::filesystem::temp_directory_path() /
                             ("mocapdb_backends_" + std::to_string(::getpid()) + ".bvh"))
                                .string();
    const auto exported = RunCommand(kMocapdb + " export " + db + " 3 -o " + Q(bvh));
    EXPECT_EQ(exported.exit_code, 0) << exported.err;
    EXPECT_GT(std::filesystem::file_size(bvh), 1000u);
    std::filesystem::remove(bvh);

    const auto removed = RunCommand(kMocapdb + " rm " + db + " 174");
    EXPECT_EQ(removed.exit_code, 0) << removed.err;
    EXPECT_EQ(Json(kMocapdb + " list " + db + " --json").size(), 173u);
    const auto check = RunCommand(kMocapdb + " check " + db);
    EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
    const nlohmann::json counted =
        Json(kMocapdb + " sql " + db + " 'SELECT count(*) AS n FROM motions' --json");
    EXPECT_EQ(counted, nlohmann::json::parse(R"([{"n": 173}])"));
    const auto refused = RunCommand(kMocapdb + " sql " + db + " 'DELETE FROM motions'");
    EXPECT_NE(refused.exit_code, 0);
    EXPECT_NE(refused.err.find("pass --write"), std::string::npos) << refused.err;
  }
  ASSERT_EQ(lists.size(), 2u);
  EXPECT_EQ(lists[0].size(), 174u);
  EXPECT_EQ(lists[0], lists[1]);
  EXPECT_EQ(walks[0], walks[1]);
  EXPECT_FALSE(walks[0].empty());
  infos[0].erase("imported_at");
  infos[1].erase("imported_at");
  infos[0].erase("source");
  infos[1].erase("source");
  EXPECT_EQ(infos[0], infos[1]);
  EXPECT_EQ(queries[0].size(), 10u);
  EXPECT_EQ(queries[0], queries[1]);
  EXPECT_EQ(dtw_queries[0].size(), 5u);
  EXPECT_EQ(dtw_queries[0], dtw_queries[1]);
}

TEST_F(BackendsEndToEndTest, ServerThatIsDownFailsEveryCommandNamingIt) {
  const std::string down = "'postgresql:///mocap?host=/nonexistent-mocapdb-socket&port=5999'";
  for (const std::string command : {"list", "info", "query"}) {
    const auto r = RunCommand(kMocapdb + " " + command + " " + down +
                              (command == "list"   ? ""
                               : command == "info" ? " 1"
                                                   : " --id 1"));
    EXPECT_EQ(r.exit_code, kExitIOError) << command << ": " << r.err;
    EXPECT_NE(r.err.find("/nonexistent-mocapdb-socket"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("could not connect"), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace mocapdb::cli
