// Tests of `mocapdb serve` over real sockets: the HTTP layer (cli/web_server.h) in process with
// cpp-httplib's client (routing, status codes, static files, the loopback Host check, the body
// limit), and the mocapdb executable started as a server (the port it announces, answers, a clean
// exit on SIGTERM, a read-only archive left byte for byte as it was).
#include "cli/web_server.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "cli/demo_motions.h"
#include "importers/bvh_writer.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/local_client.h"
#include "tests/testing/run_command.h"

extern char** environ;

namespace mocapdb {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

using mocapdb::testing::kMocapdb;

class WebServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    demo_ = cli::MakeDemoMotions(1, 1);
    path_ = dir_ / "demo.mocapdb";
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, demo_, false, &archive_));
    web_ = dir_ / "web";
    std::filesystem::create_directories(web_);
    std::ofstream(web_ / "index.html") << "<!doctype html><title>mocapdb</title>";
    std::ofstream(web_ / "app.js") << "export const x = 1;";
  }

  std::vector<cli::DemoMotion> demo_;
  mocapdb::testing::TempDir dir_;
  std::filesystem::path path_, web_;
  testing::DemoArchive archive_;
};

TEST_F(WebServerTest, RoutesTheApiAndServesTheFrontEnd) {
  cli::WebApiOptions api_options;
  api_options.max_upload_bytes = 400000;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api,
                               cli::WebApi::Open(path_, api_options));
  cli::WebServerOptions options;
  options.port = 0;
  options.web_dir = web_;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> server,
                               cli::WebServer::Start(api.get(), options));
  ASSERT_GT(server->port(), 0);
  httplib::Client client = mocapdb::testing::LocalClient(server->port());

  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->body, HasSubstr("<title>mocapdb</title>"));
  auto script = client.Get("/app.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->get_header_value("Content-Type"), "text/javascript");
  EXPECT_EQ(script->get_header_value("X-Content-Type-Options"), "nosniff");

  auto archive = client.Get("/api/archive");
  ASSERT_TRUE(archive);
  EXPECT_EQ(archive->status, 200);
  EXPECT_EQ(json::parse(archive->body)["motions"], demo_.size());
  auto listed = client.Get("/api/motions?where=content%20%3D%20%27walk%27&limit=2");
  ASSERT_TRUE(listed);
  const json list = json::parse(listed->body);
  EXPECT_EQ(list["count"], 4);
  EXPECT_EQ(list["motions"].size(), 2u);

  const int64_t walk = archive_.ids.at("demo_walk_normal_001");
  const std::string query = json({{"query", {{"id", walk}}}, {"k", 3}, {"measure", "amss"}}).dump();
  auto answer = client.Post("/api/query", query, "application/json");
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->status, 200);
  // Over HTTP, the same answer as the API itself, but the timings.
  json over_http = json::parse(answer->body), direct = api->Query(query).body;
  over_http.erase("timing");
  direct.erase("timing");
  EXPECT_EQ(over_http, direct);

  auto poses = client.Get("/api/motions/" + std::to_string(walk) + "/poses");
  ASSERT_TRUE(poses);
  EXPECT_EQ(json::parse(poses->body)["joints"].size(), demo_.front().motion.skeleton.joints.size());

  const Motion& m = demo_.front().motion;
  auto upload = client.Post("/api/uploads?name=up.bvh", WriteBvh(m, 0, m.frame_count - 1),
                            "application/octet-stream");
  ASSERT_TRUE(upload);
  EXPECT_EQ(upload->status, 200) << upload->body;
  const std::string u = json::parse(upload->body)["upload"];
  auto upload_poses = client.Get("/api/uploads/" + u + "/poses");
  ASSERT_TRUE(upload_poses);
  EXPECT_EQ(upload_poses->status, 200);

  // Errors: JSON bodies with the right status.
  auto missing = client.Get("/api/motions/9999");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_THAT(json::parse(missing->body)["error"].get<std::string>(), HasSubstr("9999"));
  auto no_route = client.Get("/api/nothing");
  ASSERT_TRUE(no_route);
  EXPECT_EQ(no_route->status, 404);
  EXPECT_THAT(no_route->body, HasSubstr("no such endpoint"));
  auto bad = client.Post("/api/query", "{", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  auto big = client.Post("/api/uploads?name=big.bvh", std::string(500000, 'x'),
                         "application/octet-stream");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  auto write = client.Post("/api/uploads/" + u + "/import", "{}", "application/json");
  ASSERT_TRUE(write);
  EXPECT_EQ(write->status, 403);
  // Files outside the front end's folder are not served.
  auto outside = client.Get("/../demo.mocapdb");
  ASSERT_TRUE(outside);
  EXPECT_NE(outside->status, 200);
  // A page from elsewhere that rebinds its name to 127.0.0.1 is refused.
  auto rebound = client.Get("/api/archive", {{"Host", "attacker.example:8080"}});
  ASSERT_TRUE(rebound);
  EXPECT_EQ(rebound->status, 403);
  server->Stop();
  EXPECT_FALSE(client.Get("/api/archive"));
}

TEST_F(WebServerTest, AnOccupiedPortIsAClearError) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api, cli::WebApi::Open(path_, {}));
  cli::WebServerOptions options;
  options.port = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> first,
                               cli::WebServer::Start(api.get(), options));
  options.port = first->port();
  Result<std::unique_ptr<cli::WebServer>> second = cli::WebServer::Start(api.get(), options);
  ASSERT_FALSE(second.ok());
  EXPECT_THAT(std::string(second.status().message()), HasSubstr("cannot listen"));
}

// Starts `mocapdb serve` with its standard error in a file; returns the pid.
pid_t Spawn(const std::vector<std::string>& args, const std::string& stderr_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

TEST_F(WebServerTest, TheExecutableServesUntilSigterm) {
  const std::string log = dir_ / "serve.log";
  const std::string before = testing::ReadWholeFile(path_);
  const pid_t pid =
      Spawn({kMocapdb, "serve", path_.string(), "--port", "0", "--web", web_.string()}, log);
  ASSERT_GT(pid, 0);
  int port = 0;
  for (int i = 0; i < 600 && port == 0; ++i) {  // up to 60 s (sanitizer builds start slowly)
    const std::string text = testing::ReadWholeFile(log);
    const size_t at = text.find("http://127.0.0.1:");
    if (at != std::string::npos) port = std::atoi(text.c_str() + at + 17);
    if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_GT(port, 0) << testing::ReadWholeFile(log);
  EXPECT_THAT(testing::ReadWholeFile(log), HasSubstr("(read-only)"));
  httplib::Client client = mocapdb::testing::LocalClient(port);
  auto archive = client.Get("/api/archive");
  ASSERT_TRUE(archive);
  EXPECT_EQ(json::parse(archive->body)["read_only"], true);
  auto query = client.Post("/api/query", json({{"query", {{"id", 1}}}, {"k", 2}}).dump(),
                           "application/json");
  ASSERT_TRUE(query);
  EXPECT_EQ(json::parse(query->body)["results"].size(), 2u);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_THAT(testing::ReadWholeFile(log), HasSubstr("stopped serving"));
  EXPECT_EQ(testing::ReadWholeFile(path_), before);  // read-only: not a byte changed
}

TEST_F(WebServerTest, TheExecutableRefusesBadArguments) {
  const testing::CommandResult missing =
      testing::RunCommand(testing::ShellQuote(kMocapdb) + " serve " + (dir_ / "none.mocapdb"));
  EXPECT_EQ(missing.exit_code, 4);
  EXPECT_THAT(missing.err, HasSubstr("no such archive"));
  const testing::CommandResult port = testing::RunCommand(
      testing::ShellQuote(kMocapdb) + " serve " + path_.string() + " --port 70000");
  EXPECT_EQ(port.exit_code, 3);
  EXPECT_THAT(port.err, HasSubstr("--port 70000"));
}

}  // namespace
}  // namespace mocapdb
