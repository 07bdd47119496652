// End-to-end tests of `mocapdb query`, `config` and `reindex` through the executable
// (tests/testing/run_command.h): on the demo set (JSON schema of the query output, the table,
// errors and exit statuses, configuration changes and reindex) and on the Bandai Namco clips in
// ../shared/data (a walk's top 5 are walks, a --where filter is respected, a 30-frame piece of a
// motion finds that motion first at the right frames).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/exit_codes.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
const std::string kPattern = "'{dataset}_{content}_{style}_{take}'";

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

class QueryDemoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bvh_ = dir_ / "bvh";
    db_ = dir_ / "demo.db";
    auto gen = RunCommand(kMocapdb + " demo-data " + Q(bvh_) + " --takes 2");
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    auto imp = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) + " --labels " + kPattern +
                          " --json");
    ASSERT_EQ(imp.exit_code, 0) << imp.err;
    import_ = nlohmann::json::parse(imp.out);
  }
  nlohmann::json QueryJson(const std::string& args, int expect_exit = 0) {
    auto r = RunCommand(kMocapdb + " query " + Q(db_) + " " + args + " --json");
    EXPECT_EQ(r.exit_code, expect_exit) << r.err;
    if (r.exit_code != 0) return {};
    return nlohmann::json::parse(r.out);
  }
  TempDir dir_;
  std::string bvh_, db_;
  nlohmann::json import_;
};

TEST_F(QueryDemoTest, ImportStoresSequencesAndTheIndex) {
  EXPECT_EQ(import_["inserted"], 32);
  EXPECT_EQ(import_["index"]["points"], 32);
  EXPECT_EQ(import_["index"]["configuration"], 1);
  auto r = RunCommand(kMocapdb + " config " + Q(db_) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto config = nlohmann::json::parse(r.out);
  EXPECT_EQ(config["configuration"]["id"], 1);
  EXPECT_EQ(config["configuration"]["summary"], "paa:5");
  EXPECT_EQ(config["motions"], 32);
  EXPECT_EQ(config["prepared"], 32);
  EXPECT_EQ(config["missing"], 0);
  EXPECT_EQ(config["changed"], false);
}

TEST_F(QueryDemoTest, JsonSchemaOfTheQueryOutput) {
  const auto out = QueryJson("--id 1 -k 5 --measure dtw --path");
  ASSERT_TRUE(out.is_object());
  for (const char* key :
       {"query", "configuration", "measure", "k", "results", "timing", "candidates", "exact"}) {
    EXPECT_TRUE(out.contains(key)) << key;
  }
  EXPECT_EQ(out["query"]["motion_id"], 1);
  EXPECT_EQ(out["query"]["name"], "demo_punch_big_001");
  EXPECT_TRUE(out["configuration"]["key"].get<std::string>().starts_with("search=1|prepare:"));
  EXPECT_EQ(out["configuration"]["id"], 1);
  EXPECT_EQ(out["measure"], "dtw");
  EXPECT_EQ(out["k"], 5);
  EXPECT_EQ(out["exact"], true);  // 31 motions pass: fewer than max(4k, 64), all reranked
  EXPECT_TRUE(out["coarse_filter"].is_null());
  EXPECT_EQ(out["candidates"], 31);
  for (const char* key : {"filter_ms", "coarse_ms", "rerank_ms", "total_ms"}) {
    EXPECT_TRUE(out["timing"][key].is_number()) << key;
  }
  ASSERT_EQ(out["results"].size(), 5u);
  double previous = 1e300;
  int rank = 1;
  for (const auto& hit : out["results"]) {
    EXPECT_EQ(hit["rank"], rank++);
    EXPECT_NE(hit["motion_id"], 1);
    EXPECT_TRUE(hit["name"].is_string());
    EXPECT_TRUE(hit["labels"].is_object());
    EXPECT_TRUE(hit["labels"].contains("content"));
    EXPECT_LE(hit["score"].get<double>(), previous);
    previous = hit["score"].get<double>();
    EXPECT_TRUE(hit["path"].is_array());
    EXPECT_FALSE(hit.contains("start_frame"));
  }
  EXPECT_EQ(out["results"][0]["labels"]["content"], "punch");
}

TEST_F(QueryDemoTest, FileQueryTableAndPartialJson) {
  const std::string clip = bvh_ + "/demo_wave_fast_002.bvh";
  auto table = RunCommand(kMocapdb + " query " + Q(db_) + " " + Q(clip) + " -k 3 --where " +
                          Q("content = 'wave'"));
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("rank"), std::string::npos);
  EXPECT_NE(table.out.find("demo_wave_fast_002"), std::string::npos);  // itself is stored too
  EXPECT_NE(table.out.find("altk, k = 3: 8 passed the filter"), std::string::npos) << table.out;
  const auto partial = QueryJson(Q(clip) + " --frames 10:39 --partial -k 2 --measure dtw");
  ASSERT_EQ(partial["results"].size(), 2u);
  EXPECT_EQ(partial["query"]["frames"], 30);
  EXPECT_EQ(partial["query"]["first_frame"], 10);
  EXPECT_EQ(partial["results"][0]["name"], "demo_wave_fast_002");
  EXPECT_EQ(partial["results"][0]["start_frame"], 10);
  EXPECT_EQ(partial["results"][0]["end_frame"], 39);
  // -o FILE writes the same JSON into a file.
  const std::string out = dir_ / "q.json";
  auto written = RunCommand(kMocapdb + " query " + Q(db_) + " --id 2 -k 1 --json -o " + Q(out));
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_EQ(nlohmann::json::parse(mocapdb::testing::ReadWholeFile(out))["results"].size(), 1u);
}

TEST_F(QueryDemoTest, ErrorsHaveClearMessagesAndExitStatuses) {
  auto r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 -k 0");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("-k 0: must be at least 1"), std::string::npos) << r.err;
  // Issue 16: the message says the rule (0 is the default count, so it is accepted).
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 --candidates -1");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--candidates -1: must be 0 (the default count) or more"), std::string::npos)
      << r.err;
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 --candidates 0 -k 1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 999");
  EXPECT_EQ(r.exit_code, kExitNotFound);
  EXPECT_NE(r.err.find("no motion 999"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 --where " + Q("contnt = 'walk'"));
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--where: no such column: contnt"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 --frames 3:3 --measure amss");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("the query has 1 frame: amss needs at least 2"), std::string::npos) << r.err;
  const std::string cmu = std::string(MOCAPDB_SHARED_DATA) + "/samples/bvh/131_01.bvh";
  if (std::filesystem::exists(cmu)) {
    r = RunCommand(kMocapdb + " query " + Q(db_) + " " + Q(cmu));
    EXPECT_EQ(r.exit_code, kExitInvalidArgument);
    EXPECT_NE(r.err.find("joints selected, the archive's configuration uses"), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("to compare across rigs, switch the archive to the canonical "
                         "configuration ('mocapdb config DB --canonical', then 'mocapdb "
                         "reindex DB')"),
              std::string::npos)
        << r.err;
  }
  r = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1 --exact --candidates 5");
  EXPECT_EQ(r.exit_code, kExitUsage);
}

TEST_F(QueryDemoTest, ConfigChangeNeedsReindexThenQueriesWork) {
  auto set = RunCommand(kMocapdb + " config " + Q(db_) + " --keep-fraction 0.3 --json");
  ASSERT_EQ(set.exit_code, 0) << set.err;
  const auto config = nlohmann::json::parse(set.out);
  EXPECT_EQ(config["changed"], true);
  EXPECT_EQ(config["configuration"]["id"], 2);
  EXPECT_EQ(config["missing"], 32);
  ASSERT_EQ(config["configurations"].size(), 2u);
  EXPECT_EQ(config["configurations"][0]["stale"], true);
  EXPECT_EQ(config["configurations"][0]["prepared"], 32);

  auto refused = RunCommand(kMocapdb + " query " + Q(db_) + " --id 1");
  EXPECT_EQ(refused.exit_code, kExitNotSupported);
  EXPECT_NE(refused.err.find("32 of 32 motions have no prepared sequences for the current "
                             "configuration 2: run `mocapdb reindex"),
            std::string::npos)
      << refused.err;

  auto reindex = RunCommand(kMocapdb + " reindex " + Q(db_) + " --json");
  ASSERT_EQ(reindex.exit_code, 0) << reindex.err;
  const auto report = nlohmann::json::parse(reindex.out);
  EXPECT_EQ(report["prepared"], 32);
  EXPECT_EQ(report["up_to_date"], 0);
  EXPECT_EQ(report["index_points"], 32);
  const auto out = QueryJson("--id 1 -k 3");
  EXPECT_EQ(out["configuration"]["id"], 2);
  EXPECT_EQ(out["results"].size(), 3u);

  // Back to the default: configuration 1 is reused, its rows are still there; --reindex works.
  auto back = RunCommand(kMocapdb + " config " + Q(db_) + " --default --json");
  ASSERT_EQ(back.exit_code, 0) << back.err;
  EXPECT_EQ(nlohmann::json::parse(back.out)["configuration"]["id"], 1);
  EXPECT_EQ(nlohmann::json::parse(back.out)["missing"], 0);
  auto again = RunCommand(kMocapdb + " config " + Q(db_) + " --summary statistics -q");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("summary: statistics"), std::string::npos) << again.out;
  auto shown = RunCommand(kMocapdb + " config " + Q(db_) + " --json");
  const auto statistics_id = nlohmann::json::parse(shown.out)["configuration"]["id"];
  EXPECT_GT(statistics_id.get<int>(), 2);  // a new id (ids are never reused)
  const auto reindexed = QueryJson("--id 1 -k 2 --reindex -q");
  EXPECT_EQ(reindexed["configuration"]["id"], statistics_id);
  EXPECT_EQ(reindexed["results"].size(), 2u);
}

TEST(QueryBandaiTest, WalksFiltersAndPartialPieces) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TempDir dir;
  const std::string db = dir / "bandai.db";
  auto imp = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(kBandai) + " --labels " + kPattern +
                        " --json -q");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const auto summary = nlohmann::json::parse(imp.out);
  ASSERT_EQ(summary["inserted"], 174);
  EXPECT_EQ(summary["index"]["points"], 174);

  const std::string walk = kBandai + "/dataset-1_walk_normal_001.bvh";
  auto r = RunCommand(kMocapdb + " query " + Q(db) + " " + Q(walk) + " -k 6 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto out = nlohmann::json::parse(r.out);
  EXPECT_EQ(out["results"][0]["name"], "dataset-1_walk_normal_001");  // itself
  EXPECT_EQ(out["exact"], false);  // 174 > 64 motions: the coarse index chose the candidates
  EXPECT_EQ(out["coarse_filter"], "coarse index");
  for (const auto& hit : out["results"]) {
    EXPECT_EQ(hit["labels"]["content"], "walk") << hit["name"];
  }

  r = RunCommand(kMocapdb + " query " + Q(db) + " " + Q(walk) + " -k 5 --json --where " +
                 Q("style = 'sad'"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  out = nlohmann::json::parse(r.out);
  ASSERT_EQ(out["results"].size(), 5u);
  for (const auto& hit : out["results"]) EXPECT_EQ(hit["labels"]["style"], "sad") << hit["name"];
  EXPECT_EQ(out["results"][0]["labels"]["content"], "walk");

  const std::string kick = kBandai + "/dataset-1_kick_normal_001.bvh";
  r = RunCommand(kMocapdb + " query " + Q(db) + " " + Q(kick) +
                 " --frames 60:89 --partial --measure dtw -k 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  out = nlohmann::json::parse(r.out);
  ASSERT_FALSE(out["results"].empty());
  EXPECT_EQ(out["results"][0]["name"], "dataset-1_kick_normal_001");
  // Within a frame or two: the piece's first frame has no predecessor for its root velocity.
  EXPECT_NEAR(out["results"][0]["start_frame"].get<int>(), 60, 2);
  EXPECT_NEAR(out["results"][0]["end_frame"].get<int>(), 89, 2);
}

}  // namespace
}  // namespace mocapdb::cli
