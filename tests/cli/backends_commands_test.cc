// eval, serve and render against both storage backends: the 174 Bandai clips imported into a
// SQLite file and into a PostgreSQL database (the tests' own cluster, a real server), then
// `mocapdb eval` prints the same table and the same JSON (but the timings) on each (Experiment
// 1; Experiment 2 reads the archive the same way and is left out for time), `mocapdb
// serve` answers its HTTP API the same on each (the archive, the motions, a query, a comparison,
// and with --write an upload imported into the server), and `mocapdb render` draws the same
// picture, byte for byte.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "storage/archive.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/test_archive.h"
// clang-format off
// After the headers that bring in Eigen: included before them, httplib.h's own includes break
// Eigen's product kernels.
#include "tests/testing/local_client.h"
// clang-format on

extern char** environ;

namespace mocapdb::cli {
namespace {

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TestArchive;
using nlohmann::json;

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

// The lines of `text` as whitespace-separated words; in the rows of eval's table (a measure or
// the "measure" header first) the fourth column, us/pair, a timing, is left out.
std::vector<std::vector<std::string>> EvalWords(const std::string& text) {
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::vector<std::string> row;
    for (std::string w; words >> w;) row.push_back(w);
    const bool table_row = !row.empty() && (row[0] == "measure" || row[0] == "altk" ||
                                            row[0] == "dtw" || row[0] == "amss");
    if (table_row && row.size() > 3) row.erase(row.begin() + 3);
    lines.push_back(std::move(row));
  }
  return lines;
}

// eval --json without the timings.
json WithoutTimings(json j) {
  for (auto& m : j["measures"]) m.erase("us_per_pair");
  return j;
}

// The clips imported once per process into each backend (ctest runs each test in a process of
// its own).
class BackendsCommandsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(kBandai)) return;
    if (!TestArchive(ArchiveKind::kPostgres).ready()) return;
    sqlite_ = new TestArchive(ArchiveKind::kSqlite);
    postgres_ = new TestArchive(ArchiveKind::kPostgres);
    for (const TestArchive* store : {sqlite_, postgres_}) {
      const auto imported =
          RunCommand(kMocapdb + " import " + Q(store->location()) + " " + Q(kBandai) +
                     " --labels '{dataset}_{content}_{style}_{take}' -q");
      EXPECT_EQ(imported.exit_code, 0) << imported.err;
    }
  }
  static void TearDownTestSuite() {
    delete sqlite_;
    delete postgres_;
    sqlite_ = postgres_ = nullptr;
  }
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    TestArchive probe(ArchiveKind::kPostgres);
    MOCAPDB_REQUIRE_TEST_ARCHIVE(probe);
    ASSERT_NE(postgres_, nullptr);
  }
  static std::vector<const TestArchive*> Both() { return {sqlite_, postgres_}; }

  static TestArchive* sqlite_;
  static TestArchive* postgres_;
};

TestArchive* BackendsCommandsTest::sqlite_ = nullptr;
TestArchive* BackendsCommandsTest::postgres_ = nullptr;

TEST_F(BackendsCommandsTest, EvalPrintsTheSameTableAndJson) {
  std::vector<std::vector<std::vector<std::string>>> tables;
  std::vector<json> loo;
  for (const TestArchive* store : Both()) {
    SCOPED_TRACE(store->location());
    const std::string eval = kMocapdb + " eval " + Q(store->location()) + " -q --label content";
    const auto table = RunCommand(eval + " --measure altk --mistakes");
    ASSERT_EQ(table.exit_code, 0) << table.err;
    tables.push_back(EvalWords(table.out));
    const auto as_json = RunCommand(eval + " --measure altk --json");
    ASSERT_EQ(as_json.exit_code, 0) << as_json.err;
    loo.push_back(WithoutTimings(json::parse(as_json.out)));
    const auto bad = RunCommand(kMocapdb + " eval " + Q(store->location()) + " --label contnt");
    EXPECT_EQ(bad.exit_code, 3) << bad.err;
    EXPECT_NE(bad.err.find("contnt"), std::string::npos) << bad.err;
  }
  ASSERT_EQ(tables.size(), 2u);
  ASSERT_GT(tables[0].size(), 3u);
  EXPECT_EQ(tables[0], tables[1]);
  EXPECT_EQ(loo[0]["motions"], 174);
  EXPECT_GT(loo[0]["measures"][0]["correct"].get<int>(), 140);
  EXPECT_EQ(loo[0], loo[1]);
}

// Starts `mocapdb serve` with its standard error in `log`; the pid, and the port it announced
// (0 if none within 60 s: sanitizer builds start slowly).
pid_t Serve(const std::vector<std::string>& args, const std::string& log, int* port) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all = {kMocapdb, "serve"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (const std::string& a : all) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  *port = 0;
  for (int i = 0; pid > 0 && i < 600 && *port == 0; ++i) {
    const std::string text = mocapdb::testing::ReadWholeFile(log);
    const size_t at = text.find("http://127.0.0.1:");
    if (at != std::string::npos) *port = std::atoi(text.c_str() + at + 17);
    if (*port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pid;
}

// Stops a server started by Serve; its exit status (-1 if it did not exit normally).
int Stop(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

// What `mocapdb serve` answers on one archive, as JSON without what differs by place or time
// (the archive's path, the import times and sources, the query timings).
// A PostgreSQL archive is served from its URI with a password (the test cluster trusts its
// local users, so it is not checked): the password never shows in an answer.
json ServedAnswers(const TestArchive& store, const std::string& log) {
  int port = 0;
  const std::string location = store.kind() == ArchiveKind::kPostgres
                                   ? store.location() + "&password=s3cret"
                                   : store.location();
  const std::string name = ArchiveDisplayName(location);
  const pid_t pid = Serve({location, "--port", "0"}, log, &port);
  EXPECT_GT(port, 0) << mocapdb::testing::ReadWholeFile(log);
  json out;
  if (port == 0) {
    if (pid > 0) Stop(pid);
    return out;
  }
  httplib::Client client = mocapdb::testing::LocalClient(port);
  const auto get = [&](const std::string& path) {
    auto r = client.Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return json();
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
    return json{{"status", r->status}, {"body", json::parse(r->body)}};
  };
  const auto post = [&](const std::string& path, const json& body) {
    auto r = client.Post(path, body.dump(), "application/json");
    EXPECT_TRUE(r) << path;
    if (!r) return json();
    json answer = json::parse(r->body);
    answer.erase("timing");
    return json{{"status", r->status}, {"body", answer}};
  };
  json archive = get("/api/archive");
  EXPECT_EQ(archive["body"]["read_only"], true);
  EXPECT_EQ(archive["body"]["path"], name);
  archive["body"].erase("path");
  out["archive"] = archive;
  json motions = get("/api/motions?where=content%20%3D%20%27walk%27&limit=5&offset=2");
  for (auto& m : motions["body"]["motions"]) {
    m.erase("imported_at");
    m.erase("source");
  }
  out["motions"] = motions;
  json one = get("/api/motions/7");
  one["body"].erase("imported_at");
  one["body"].erase("source");
  out["motion"] = one;
  out["poses"] = get("/api/motions/7/poses");
  out["query"] = post("/api/query", {{"query", {{"id", 1}}}, {"k", 5}});
  out["dtw"] = post("/api/query", {{"query", {{"id", 12}, {"frames", "10:60"}}},
                                   {"k", 4},
                                   {"measure", "dtw"},
                                   {"partial", true},
                                   {"where", "style != 'active'"}});
  out["compare"] = post("/api/compare", {{"query", {{"id", 2}}}, {"match", {{"id", 3}}}});
  out["missing"] = post("/api/query", {{"query", {{"id", 9999}}}});
  out["refused"] = post("/api/uploads/u1/import", json::object());
  EXPECT_EQ(Stop(pid), 0) << mocapdb::testing::ReadWholeFile(log);
  // The errors name the archive: as DB, to compare the backends.
  std::string text = out.dump();
  EXPECT_EQ(text.find("s3cret"), std::string::npos) << text;
  EXPECT_EQ(mocapdb::testing::ReadWholeFile(log).find("s3cret"), std::string::npos);
  for (size_t at = text.find(name); at != std::string::npos; at = text.find(name, at)) {
    text.replace(at, name.size(), "DB");
  }
  return json::parse(text);
}

TEST_F(BackendsCommandsTest, ServeAnswersTheSameOnBothBackends) {
  const std::string log = ::testing::TempDir() + "mocapdb_serve_" + std::to_string(::getpid());
  std::vector<json> answers;
  for (const TestArchive* store : Both()) {
    SCOPED_TRACE(store->location());
    answers.push_back(ServedAnswers(*store, log + ".log"));
    EXPECT_NE(mocapdb::testing::ReadWholeFile(log + ".log")
                  .find("serving " + ArchiveDisplayName(store->location())),
              std::string::npos)
        << mocapdb::testing::ReadWholeFile(log + ".log");
  }
  ASSERT_EQ(answers.size(), 2u);
  EXPECT_EQ(answers[0]["archive"]["body"]["motions"], 174);
  EXPECT_EQ(answers[0]["query"]["body"]["results"].size(), 5u);
  EXPECT_EQ(answers[0]["dtw"]["status"], 200) << answers[0]["dtw"];
  EXPECT_EQ(answers[0]["compare"]["status"], 200) << answers[0]["compare"];
  EXPECT_EQ(answers[0]["missing"]["status"], 404);
  EXPECT_EQ(answers[0]["refused"]["status"], 403);
  for (const char* part :
       {"archive", "motions", "motion", "poses", "query", "dtw", "compare", "missing", "refused"}) {
    EXPECT_EQ(answers[0][part], answers[1][part]) << part;
  }

  // With --write an upload is imported into the archive: the server's too.
  const std::string clip = kBandai + "/dataset-1_walk_active_001.bvh";
  // Another frame time: new content (the clip's own bytes are stored already: "skipped").
  std::string bytes = mocapdb::testing::ReadWholeFile(clip);
  const size_t frame_time = bytes.find("Frame Time:");
  ASSERT_NE(frame_time, std::string::npos);
  bytes.replace(frame_time, bytes.find('\n', frame_time) - frame_time, "Frame Time: 0.02");
  std::vector<json> imports;
  for (const TestArchive* store : Both()) {
    SCOPED_TRACE(store->location());
    int port = 0;
    const pid_t pid = Serve({store->location(), "--port", "0", "--write"}, log + ".log", &port);
    ASSERT_GT(port, 0) << mocapdb::testing::ReadWholeFile(log + ".log");
    httplib::Client client = mocapdb::testing::LocalClient(port);
    auto upload = client.Post("/api/uploads?name=renamed.bvh", bytes, "application/octet-stream");
    ASSERT_TRUE(upload);
    EXPECT_EQ(upload->status, 200) << upload->body;
    const std::string u = json::parse(upload->body)["upload"];
    auto imported =
        client.Post("/api/uploads/" + u + "/import", json::object().dump(), "application/json");
    ASSERT_TRUE(imported);
    EXPECT_EQ(imported->status, 200) << imported->body;
    imports.push_back(json::parse(imported->body));
    auto archive = client.Get("/api/archive");
    ASSERT_TRUE(archive);
    EXPECT_EQ(json::parse(archive->body)["motions"], 175) << archive->body;
    EXPECT_EQ(Stop(pid), 0) << mocapdb::testing::ReadWholeFile(log + ".log");
    const auto listed = RunCommand(kMocapdb + " list " + Q(store->location()) + " --json");
    ASSERT_EQ(listed.exit_code, 0) << listed.err;
    EXPECT_EQ(json::parse(listed.out).size(), 175u);
  }
  ASSERT_EQ(imports.size(), 2u);
  EXPECT_EQ(imports[0]["status"], "inserted") << imports[0];
  EXPECT_EQ(imports[0], imports[1]);
  std::filesystem::remove(log + ".log");
}

TEST_F(BackendsCommandsTest, RenderDrawsTheSamePictures) {
  const std::string base = ::testing::TempDir() + "mocapdb_render_" + std::to_string(::getpid());
  const std::vector<std::string> renders = {
      "--query 2 --match 3 -o {out}.png",
      "--query 2 -o {out}.svg",  // the best match, found by the same search on each
      "--query 5 --frames 10:70 --measure dtw --partial --what matrix -o {out}.svg",
  };
  for (size_t i = 0; i < renders.size(); ++i) {
    SCOPED_TRACE(renders[i]);
    std::vector<std::string> pictures;
    for (const TestArchive* store : Both()) {
      std::string args = renders[i];
      const std::string out = base + "_" + std::to_string(pictures.size());
      args.replace(args.find("{out}"), 5, out);
      const auto r = RunCommand(kMocapdb + " render " + Q(store->location()) + " " + args);
      EXPECT_EQ(r.exit_code, 0) << store->location() << ": " << r.err;
      const std::string file = out + args.substr(args.size() - 4);
      pictures.push_back(mocapdb::testing::ReadWholeFile(file));
      std::filesystem::remove(file);
    }
    ASSERT_EQ(pictures.size(), 2u);
    EXPECT_GT(pictures[0].size(), 1000u);
    EXPECT_TRUE(pictures[0] == pictures[1]) << "the pictures differ";
  }
  // A match that is not stored: the same error on each.
  std::vector<std::pair<int, std::string>> missing;
  for (const TestArchive* store : Both()) {
    const auto r = RunCommand(kMocapdb + " render " + Q(store->location()) +
                              " --query 2 --match 9999 -o " + Q(base + ".png"));
    const size_t at = r.err.find("9999");
    missing.emplace_back(r.exit_code, at == std::string::npos ? r.err : r.err.substr(at));
  }
  EXPECT_EQ(missing[0].first, 4);
  EXPECT_EQ(missing[0], missing[1]);
}

}  // namespace
}  // namespace mocapdb::cli
