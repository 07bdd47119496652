// A sharded archive (storage/shard_set.h, search/sharded_search.h, docs/scale.md "Shards") on
// real servers: 3 shard clusters on distinct ports of 127.0.0.1, started and stopped by the test
// (scripts/test_postgres.sh start-shards / stop-shards, whatever happens), listed in a NAME.shards
// file, and one single server (the tests' own cluster) holding the same clips (every other
// Bandai clip):
// - import places every clip on exactly one shard (by its content hash; none lost, none twice);
// - 20 queries per measure (--exact) give the same ranks, names and scores on the shards as on
//   the single server, and so do --where, partial queries (subsequence and sliding window) and a
//   query by file; each hit names its shard and its id there;
// - rebalancing (`mocapdb rebalance`): the clips imported on the first 2 shards, the third
//   appended to the list and the motions moved: every content hash exactly once, each on the shard
//   ShardOf names, its labels, prepared row and suggestions with it; 20 queries before (on 2
//   shards) and after (on 3) give the single server's names and scores; a pass stopped between
//   a copy and its removal (the copies made beforehand on the new shard) is mended by the next;
//   a second pass moves nothing; a shard down fails the pass naming it, with nothing lost;
// - one shard stopped: a query fails (exit 6, as for any unreachable server) naming its host and
//   port; with --partial-shards the others answer, marked partial (exit 1), never silently.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "storage/shard_set.h"
#include "tests/testing/free_port.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;
using mocapdb::testing::CommandResult;
using mocapdb::testing::FreePort;
using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::PgQuery;
using mocapdb::testing::RunCommand;
using mocapdb::testing::ShellQuote;
using mocapdb::testing::TestArchive;

const std::string kScript = std::string(MOCAPDB_SOURCE_DIR) + "/scripts/test_postgres.sh";
constexpr int kShards = 3;

// The shard servers and their list, stopped and removed when the test ends however it ends.
class Shards {
 public:
  Shards() : dir_("/tmp/mocapdb-pg-shards-" + std::to_string(::getpid())) {
    std::string ports;
    while (static_cast<int>(ports_.size()) < kShards) {
      const int p = FreePort();
      if (std::find(ports_.begin(), ports_.end(), p) == ports_.end()) ports_.push_back(p);
    }
    for (int p : ports_) ports += " " + std::to_string(p);
    const CommandResult r =
        RunCommand("bash " + ShellQuote(kScript) + " start-shards " + dir_ + ports);
    started_ = r.exit_code == 0;
    error_ = r.err;
    list_ = dir_ + "-list/bandai.shards";
    first_two_ = dir_ + "-list/two.shards";
    fs::create_directories(fs::path(list_).parent_path());
    std::ofstream(list_) << "# the test's shards\n" << r.out;
    std::ofstream(first_two_) << r.out.substr(0, r.out.find('\n', r.out.find('\n') + 1) + 1);
  }
  ~Shards() {
    (void)RunCommand("bash " + ShellQuote(kScript) + " stop-shards " + dir_);
    fs::remove_all(fs::path(list_).parent_path());
  }
  Shards(const Shards&) = delete;
  Shards& operator=(const Shards&) = delete;

  bool started() const { return started_; }
  const std::string& error() const { return error_; }
  const std::string& list() const { return list_; }
  const std::string& first_two() const { return first_two_; }  // the list before the third
  std::string location(int i) const {
    return "postgresql://postgres@127.0.0.1:" + std::to_string(ports_[i]) + "/postgres";
  }
  int port(int i) const { return ports_[i]; }
  bool Stop(int i) const {
    return RunCommand("bash " + ShellQuote(kScript) + " stop-shard " + dir_ + " " +
                      std::to_string(i))
               .exit_code == 0;
  }

 private:
  std::string dir_, list_, first_two_;
  std::vector<int> ports_;
  bool started_ = false;
  std::string error_;
};

std::string Q(const std::string& s) { return ShellQuote(s); }

// (rank, name, score, segment) of each hit of a `query --json` output, the same on both sides.
std::vector<std::string> Ranked(const nlohmann::json& out) {
  std::vector<std::string> rows;
  for (const auto& hit : out["results"]) {
    char score[64];
    std::snprintf(score, sizeof score, "%.17g", hit["score"].get<double>());
    std::string row =
        std::to_string(hit["rank"].get<int>()) + " " + hit["name"].get<std::string>() + " " + score;
    if (hit.contains("start_frame")) {
      row += " " + std::to_string(hit["start_frame"].get<int>()) + ":" +
             std::to_string(hit["end_frame"].get<int>());
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// Ranked's rows of the extension's similar(id) on the single server (the same answer as its
// `mocapdb query --id`: tests/sql/postgres_extension_test.cc), without a process per query.
std::vector<std::string> SqlRanked(const std::string& db, const std::string& id,
                                   const std::string& measure) {
  std::vector<std::string> rows;
  for (const std::string& row :
       PgQuery(db, "SELECT rank || '|' || name || '|' || score::text FROM similar(" + id +
                       "::bigint, '" + measure + "', 10, exact => true)")) {
    const size_t a = row.find('|'), b = row.rfind('|');
    char score[64];
    std::snprintf(score, sizeof score, "%.17g", std::stod(row.substr(b + 1)));
    rows.push_back(row.substr(0, a) + " " + row.substr(a + 1, b - a - 1) + " " + score);
  }
  return rows;
}

// `eval --json` without the keys that differ between equal runs on other archives: the motion
// ids (*_id) and the time per pair.
nlohmann::json WithoutIdsAndTimes(const nlohmann::json& j) {
  if (j.is_array()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& e : j) out.push_back(WithoutIdsAndTimes(e));
    return out;
  }
  if (!j.is_object()) return j;
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, value] : j.items()) {
    if (key == "us_per_pair" || (key.size() > 3 && key.substr(key.size() - 3) == "_id")) continue;
    out[key] = WithoutIdsAndTimes(value);
  }
  return out;
}

nlohmann::json Query(const std::string& db, const std::string& args, CommandResult* r = nullptr) {
  CommandResult run = RunCommand(kMocapdb + " query " + Q(db) + " " + args + " --json");
  if (r != nullptr) *r = run;
  EXPECT_EQ(run.exit_code, 0) << args << ": " << run.err;
  if (run.exit_code != 0) return nlohmann::json::object({{"results", nlohmann::json::array()}});
  return nlohmann::json::parse(run.out);
}

TEST(PostgresShardsTest, ShardsRebalanceWithoutLossAnswerAsOneServerAndAShardDownIsAnError) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TestArchive single(ArchiveKind::kPostgres);
  MOCAPDB_REQUIRE_TEST_ARCHIVE(single);
  Shards shards;
  ASSERT_TRUE(shards.started()) << shards.error();

  // Every other Bandai clip (87 of 174), to keep the test's time down.
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(kBandai)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::string clips;
  for (size_t i = 0; i < files.size(); i += 2) clips += " " + Q(files[i]);
  const std::string labels = " --labels '{dataset}_{content}_{style}_{take}' -q";
  // The clips on the first two shards; the third is appended to the list and rebalanced below.
  const CommandResult sharded_import =
      RunCommand(kMocapdb + " import " + Q(shards.first_two()) + clips + labels);
  ASSERT_EQ(sharded_import.exit_code, 0) << sharded_import.err;
  const CommandResult single_import =
      RunCommand(kMocapdb + " import " + Q(single.location()) + clips + labels);
  ASSERT_EQ(single_import.exit_code, 0) << single_import.err;
  // The extension reads the archive's tables, so it is created after the first import.
  for (int i = 0; i < 2; ++i) PgQuery(shards.location(i), "CREATE EXTENSION mocapdb");
  PgQuery(single.location(), "CREATE EXTENSION IF NOT EXISTS mocapdb");

  const auto single_rows = PgQuery(single.location(),
                                   "SELECT name || '|' || id || '|' || content_hash FROM "
                                   "mocapdb.motions ORDER BY id");
  ASSERT_EQ(single_rows.size(), (files.size() + 1) / 2);
  std::vector<std::pair<std::string, std::string>> motions;  // (single id, name)
  std::map<std::string, std::string> hash_of;                // name -> content hash
  for (const std::string& row : single_rows) {
    const size_t a = row.find('|'), b = row.rfind('|');
    motions.emplace_back(row.substr(a + 1, b - a - 1), row.substr(0, a));
    hash_of[row.substr(0, a)] = row.substr(b + 1);
  }
  // Where each clip is on the first n shards: exactly one shard, the one ShardOf names (so the
  // counts per shard are the placement function's), with its 4 labels and its prepared row.
  const auto placement = [&](int n) {
    std::map<std::string, std::pair<int, std::string>> where;  // name -> (shard, id)
    for (int i = 0; i < n; ++i) {
      const auto rows = PgQuery(shards.location(i),
                                "SELECT m.name || '|' || m.id || '|' || m.content_hash || '|' || "
                                "(SELECT count(*) FROM mocapdb.labels l WHERE l.motion_id = m.id) "
                                "|| '|' || (SELECT count(*) FROM mocapdb.prepared p WHERE "
                                "p.motion_id = m.id) FROM mocapdb.motions m");
      EXPECT_GT(rows.size(), 10u) << "shard " << i;
      for (const std::string& row : rows) {
        std::vector<std::string> f;
        for (size_t at = 0;;) {
          const size_t bar = row.find('|', at);
          f.push_back(row.substr(at, bar == std::string::npos ? bar : bar - at));
          if (bar == std::string::npos) break;
          at = bar + 1;
        }
        EXPECT_EQ(where.count(f[0]), 0u) << f[0] << " on two shards";
        EXPECT_EQ(f[2], hash_of.at(f[0])) << f[0];
        EXPECT_EQ(storage::ShardOf(f[2], n), i) << f[0] << " on the wrong shard";
        EXPECT_EQ(f[3], "4") << f[0] << ": labels";
        EXPECT_EQ(f[4], "1") << f[0] << ": prepared rows";
        where[f[0]] = {i, f[1]};
      }
    }
    EXPECT_EQ(where.size(), motions.size());
    return where;
  };
  std::map<std::string, std::pair<int, std::string>> where_is = placement(2);
  const auto on_shards = [&](const std::string& name) {  // `--id --shard` of a motion there
    const auto& [shard, id] = where_is.at(name);
    return "--id " + id + " --shard " + std::to_string(shard);
  };

  // Before: 20 queries on the 2 shards give the single server's names and scores.
  const auto twenty_queries = [&](const std::string& list) {
    for (int q = 0; q < 20; ++q) {
      const auto& [id, name] = motions[(q * 37 + 3) % motions.size()];
      SCOPED_TRACE(list + " altk " + name);
      const std::vector<std::string> expected = SqlRanked(single.location(), id, "altk");
      ASSERT_EQ(expected.size(), 10u);
      EXPECT_EQ(Ranked(Query(list, on_shards(name) + " --measure altk -k 10 --exact")), expected);
    }
  };
  twenty_queries(shards.first_two());

  // A pass stopped between copies and removals, simulated: 3 of the motions the third shard will
  // take are on it already (imported there directly: the same content hash and labels), and
  // still on their old shards. Two moving motions carry a suggested label.
  std::vector<std::string> to_third;
  for (const auto& [id, name] : motions) {
    if (storage::ShardOf(hash_of.at(name), 3) == 2) to_third.push_back(name);
  }
  ASSERT_GT(to_third.size(), 10u);
  std::string copied;
  for (int i = 0; i < 3; ++i) copied += " " + Q(kBandai + "/" + to_third[i] + ".bvh");
  const CommandResult copy =
      RunCommand(kMocapdb + " import " + Q(shards.location(2)) + copied + labels);
  ASSERT_EQ(copy.exit_code, 0) << copy.err;
  for (const std::string& name : {to_third[0], to_third[5]}) {
    const auto& [shard, id] = where_is.at(name);
    PgQuery(shards.location(shard), "INSERT INTO mocapdb.suggested_labels VALUES (" + id +
                                        ", 'mood', 'calm', 0.75, 'test', '2026-01-01T00:00:00Z')");
  }
  // Kept: the motions on their shard already, the 3 copies among them.
  const int kept_expected = static_cast<int>(motions.size() - to_third.size()) + 3;
  const auto rebalance = [&](const std::string& flags) {
    const CommandResult r =
        RunCommand(kMocapdb + " rebalance " + Q(shards.list()) + " --json" + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
  };
  // --dry-run counts and writes nothing.
  nlohmann::json pass = rebalance(" --dry-run");
  EXPECT_EQ(pass.value("moved", -1), static_cast<int>(to_third.size()) - 3);
  EXPECT_EQ(pass.value("duplicates_removed", -1), 3);
  EXPECT_EQ(pass.value("kept", -1), kept_expected);
  EXPECT_EQ(PgQuery(shards.location(2), "SELECT count(*) FROM mocapdb.motions"),
            std::vector<std::string>{"3"});
  // The pass: the rest copied, the 3 copies' originals removed.
  pass = rebalance("");
  EXPECT_EQ(pass.value("moved", -1), static_cast<int>(to_third.size()) - 3);
  EXPECT_EQ(pass.value("duplicates_removed", -1), 3);
  EXPECT_EQ(pass.value("kept", -1), kept_expected);
  ASSERT_EQ(pass["shards"].size(), 3u);
  EXPECT_EQ(pass["shards"][2].value("after", -1), static_cast<int>(to_third.size()));
  where_is = placement(3);
  for (const std::string& name : {to_third[0], to_third[5]}) {
    EXPECT_EQ(PgQuery(shards.location(2),
                      "SELECT s.value || ' ' || s.confidence FROM mocapdb.suggested_labels s "
                      "JOIN mocapdb.motions m ON m.id = s.motion_id WHERE m.name = '" +
                          name + "'"),
              std::vector<std::string>{"calm 0.75"})
        << name;
  }
  // A second pass moves nothing.
  pass = rebalance("");
  EXPECT_EQ(pass.value("moved", -1), 0);
  EXPECT_EQ(pass.value("duplicates_removed", -1), 0);
  EXPECT_EQ(pass.value("kept", -1), static_cast<int>(motions.size()));
  PgQuery(shards.location(2), "CREATE EXTENSION mocapdb");
  // After: the same 20 queries on the 3 shards are the first 20 of the 60 below.

  // 20 queries per measure, spread over the archive; the first also by `mocapdb query` on the
  // single server.
  const nlohmann::json cli_single =
      Query(single.location(), "--id " + motions[3].first + " --measure altk -k 10 --exact");
  EXPECT_EQ(Ranked(cli_single), SqlRanked(single.location(), motions[3].first, "altk"));
  for (const std::string measure : {"altk", "dtw", "amss"}) {
    for (int q = 0; q < 20; ++q) {
      const auto& [id, name] = motions[(q * 37 + 3) % motions.size()];
      SCOPED_TRACE(measure + " " + name);
      const std::string args = " --measure " + measure + " -k 10 --exact";
      const std::vector<std::string> expected = SqlRanked(single.location(), id, measure);
      const nlohmann::json got = Query(shards.list(), on_shards(name) + args);
      ASSERT_EQ(expected.size(), 10u);
      EXPECT_EQ(Ranked(got), expected);
      EXPECT_FALSE(got["partial_shards"].get<bool>());
      EXPECT_EQ(got["passed_filter"].get<size_t>(), motions.size() - 1);
      // Each hit names its shard and its id there.
      for (const auto& hit : got["results"]) {
        const auto& [shard, shard_id] = where_is.at(hit["name"].get<std::string>());
        EXPECT_EQ(hit["shard"].get<int>(), shard);
        EXPECT_EQ(std::to_string(hit["motion_id"].get<int64_t>()), shard_id);
      }
    }
  }

  // --where, partial queries of both modes, a query by file.
  const std::string name = motions[40].second;
  const std::string file = Q(kBandai + "/" + motions[77].second + ".bvh");
  ASSERT_TRUE(fs::exists(kBandai + "/" + motions[77].second + ".bvh"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--where \"style = 'sad'\" --measure dtw -k 5 --exact", ""},
      {"--where \"content = 'walk' OR style = 'happy'\" -k 7 --exact", ""},
      {"--partial --frames 10:70 -k 6 --exact", ""},
      {"--partial --slide 8 --frames 20:60 --measure dtw -k 4 --exact", ""},
      {"--partial --frames 5:50 --measure amss -k 4 --exact", ""},
      {"-k 5 --measure dtw --exact", file},
      {"-k 5 --partial --frames 0:40 --exact", file},
  };
  for (const auto& [args, clip] : cases) {
    SCOPED_TRACE(args + " " + clip);
    const nlohmann::json expected =
        Query(single.location(), (clip.empty() ? "--id " + motions[40].first : clip) + " " + args);
    const nlohmann::json got =
        Query(shards.list(), (clip.empty() ? on_shards(name) : clip) + " " + args);
    ASSERT_FALSE(expected["results"].empty());
    EXPECT_EQ(Ranked(got), Ranked(expected));
  }

  // eval (Experiment 1, every measure) on the shards is eval on the single server: every figure
  // the same, but the motion ids (per shard there) and the time per pair.
  const auto eval = [&](const std::string& db) {
    const CommandResult r = RunCommand(kMocapdb + " eval " + Q(db) +
                                       " --label content --measure altk,dtw,amss --json -q");
    EXPECT_EQ(r.exit_code, 0) << db << ": " << r.err;
    return r.exit_code == 0 ? WithoutIdsAndTimes(nlohmann::json::parse(r.out)) : nlohmann::json();
  };
  const nlohmann::json eval_single = eval(single.location());
  ASSERT_TRUE(eval_single.contains("measures")) << eval_single.dump();
  EXPECT_EQ(eval_single["motions"].get<int>(), static_cast<int>(motions.size()));
  EXPECT_EQ(eval(shards.list()), eval_single);

  // --id without --shard, and a shard the list lacks: errors saying what to give.
  CommandResult bad = RunCommand(kMocapdb + " query " + Q(shards.list()) + " --id 3");
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("ids are per shard: give the motion's shard with --shard S"),
            std::string::npos)
      << bad.err;
  bad = RunCommand(kMocapdb + " query " + Q(shards.list()) + " --id 3 --shard 7");
  EXPECT_EQ(bad.exit_code, 3);
  EXPECT_NE(bad.err.find("lists 3 shards"), std::string::npos) << bad.err;

  // One shard down: the query fails naming it; with --partial-shards the others answer, marked.
  ASSERT_TRUE(shards.Stop(1));
  const std::string host = "127.0.0.1:" + std::to_string(shards.port(1));
  const std::string query_args = " " + file + " -k 10 --exact --json";
  CommandResult down = RunCommand(kMocapdb + " query " + Q(shards.list()) + query_args);
  EXPECT_EQ(down.exit_code, 6) << down.err;
  EXPECT_NE(down.err.find(host), std::string::npos) << down.err;
  EXPECT_TRUE(down.out.empty());
  CommandResult partial =
      RunCommand(kMocapdb + " query " + Q(shards.list()) + query_args + " --partial-shards");
  EXPECT_EQ(partial.exit_code, 1) << partial.err;
  EXPECT_NE(partial.err.find("partial answer, without shard 1"), std::string::npos) << partial.err;
  EXPECT_NE(partial.err.find(host), std::string::npos) << partial.err;
  const nlohmann::json answer = nlohmann::json::parse(partial.out);
  EXPECT_TRUE(answer["partial_shards"].get<bool>());
  EXPECT_FALSE(answer["shards"][1]["answered"].get<bool>());
  ASSERT_EQ(answer["results"].size(), 10u);
  for (const auto& hit : answer["results"]) EXPECT_NE(hit["shard"].get<int>(), 1);
  const CommandResult table =
      RunCommand(kMocapdb + " query " + Q(shards.list()) + " " + file + " -k 3 --partial-shards");
  EXPECT_EQ(table.exit_code, 1);
  EXPECT_NE(table.out.find("PARTIAL: 1 of 3 shards did not answer"), std::string::npos)
      << table.out;

  // A rebalance with a shard down fails naming it, before anything moves.
  const std::string count = "SELECT count(*) FROM mocapdb.motions";
  const auto on_0 = PgQuery(shards.location(0), count), on_2 = PgQuery(shards.location(2), count);
  const CommandResult down_pass = RunCommand(kMocapdb + " rebalance " + Q(shards.list()));
  EXPECT_EQ(down_pass.exit_code, 6) << down_pass.err;
  EXPECT_NE(down_pass.err.find(host), std::string::npos) << down_pass.err;
  EXPECT_EQ(PgQuery(shards.location(0), count), on_0);
  EXPECT_EQ(PgQuery(shards.location(2), count), on_2);
}

}  // namespace
}  // namespace mocapdb::cli
