// Tests of `mocapdb serve` for a team (issue 22): the tokens file (cli/tokens.h) with exact
// digests and messages; the failed-attempt limit (cli/auth.h) on an injected clock; the HTTP
// layer with an Authenticator (401 / 403 / 429 as JSON, the archive unchanged by refused
// requests, the write role importing), the browser headers (CSP, no CORS unless configured, no
// cookies); the session pool's lanes (a held query session leaves listings free and makes a
// query wait only up to its limit), the time limit (503 with a message) and the frames limit;
// concurrent queries on both backends equal to sequential ones; and the executable: refusal on
// 0.0.0.0 without tokens, SIGHUP revocation, a log without tokens, HTTPS with a certificate made
// here by openssl, and plain HTTP to the HTTPS port refused.
// (cli/web_server.h first: httplib.h brings <resolv.h>, whose _res macro breaks Eigen's headers
// when they come after it.)
// clang-format off
#include "cli/web_server.h"
// clang-format on

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "cli/auth.h"
#include "cli/demo_motions.h"
#include "cli/tokens.h"
#include "cli/web_api.h"
#include "importers/bvh_writer.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/local_client.h"
#include "tests/testing/run_command.h"
#include "tests/testing/test_archive.h"

extern char** environ;

namespace mocapdb {
namespace {

using cli::Role;
using nlohmann::json;
using ::testing::HasSubstr;
using testing::kMocapdb;
using ::testing::Not;

constexpr const char* kReadToken = "abcdefghijklmnopqrstu";
constexpr const char* kWriteToken = "writer-token-0123456789";

std::string Hex(const cli::TokenDigest& d) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (uint8_t b : d) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

std::string ErrorOf(const std::string& body) {
  const json j = json::parse(body, nullptr, false);
  return j.is_object() && j.contains("error") ? j["error"].get<std::string>() : "(no JSON error)";
}

TEST(TokenTableTest, HashesAreOpenSslSha256) {
  EXPECT_EQ(Hex(cli::Sha256("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Hex(cli::Sha256(kReadToken)),
            "25f62a5a3d414ec6e20907df7f367f2b72625aade552db64c07933f6044fc49a");
}

TEST(TokenTableTest, ClearAndHashedTokensWithRoles) {
  const std::string text =
      std::string("# team tokens\n\n") + kWriteToken +
      " write\n"
      "  sha256:25F62A5A3D414EC6E20907DF7F367F2B72625AADE552DB64C07933F6044FC49A"
      "\tread\r\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(cli::TokenTable table, cli::TokenTable::Parse(text, "t.txt"));
  EXPECT_EQ(table.size(), 2u);
  EXPECT_EQ(table.Find(kWriteToken), Role::kWrite);
  EXPECT_EQ(table.Find(kReadToken), Role::kRead);
  EXPECT_EQ(table.Find("abcdefghijklmnopqrsT"), Role::kNone);
  EXPECT_EQ(table.Find(""), Role::kNone);
  // The hashed form itself is not a token.
  EXPECT_EQ(table.Find("sha256:25f62a5a3d414ec6e20907df7f367f2b72625aade552db64c07933f6044fc49a"),
            Role::kNone);
}

TEST(TokenTableTest, BadLinesNameTheLineNeverTheToken) {
  const auto error = [](const std::string& text) {
    Result<cli::TokenTable> t = cli::TokenTable::Parse(text, "t.txt");
    return t.ok() ? std::string("ok") : t.status().ToString();
  };
  EXPECT_THAT(error("# x\nabcdefghijklmnopqrstu\n"),
              HasSubstr("t.txt:2: expected `TOKEN ROLE`, found 1 field"));
  EXPECT_THAT(error("abcdefghijklmnopqrstu read extra\n"), HasSubstr("t.txt:1: expected `TOKEN "
                                                                     "ROLE`, found 3 fields"));
  EXPECT_THAT(error("abcdefghijklmnopqrstu admin\n"),
              HasSubstr("t.txt:1: role must be read or write, got 'admin'"));
  const std::string short_token = error("short read\n");
  EXPECT_THAT(short_token, HasSubstr("t.txt:1: a clear token needs at least 16 characters"));
  EXPECT_THAT(short_token, Not(HasSubstr("short ")));
  EXPECT_THAT(error("sha256:abcd read\n"),
              HasSubstr("t.txt:1: sha256: must be followed by 64 hex digits"));
  EXPECT_THAT(error("abcdefghijklmnopqrstu read\n\nabcdefghijklmnopqrstu write\n"),
              HasSubstr("t.txt:3: the same token as line 1"));
  EXPECT_THAT(error("# only a comment\n"), HasSubstr("t.txt: no tokens"));
  Result<cli::TokenTable> missing = cli::TokenTable::Load("/nonexistent/tokens.txt");
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().ToString(), HasSubstr("/nonexistent/tokens.txt: cannot read"));
}

cli::TokenTable Tokens() {
  return cli::TokenTable::Parse(std::string(kReadToken) + " read\n" + kWriteToken + " write\n",
                                "tokens")
      .value();
}

TEST(AuthenticatorTest, OpenWithoutTokens) {
  cli::Authenticator open(std::nullopt, Role::kRead);
  EXPECT_FALSE(open.enabled());
  const cli::AuthDecision d = open.Check("", "10.0.0.1");
  EXPECT_EQ(d.status, 200);
  EXPECT_EQ(d.role, Role::kRead);
}

TEST(AuthenticatorTest, FailedAttemptsAreLimitedPerAddress) {
  cli::AuthOptions options;
  options.max_failures = 3;
  options.window_seconds = 60;
  cli::Authenticator auth(Tokens(), Role::kNone, options);
  const auto t0 = cli::Authenticator::Clock::now();
  const std::string right = std::string("Bearer ") + kReadToken;
  // No header: 401, not counted.
  for (int i = 0; i < 5; ++i) {
    const cli::AuthDecision d = auth.Check("", "10.0.0.1", t0);
    EXPECT_EQ(d.status, 401);
    EXPECT_FALSE(d.failed_attempt);
  }
  EXPECT_EQ(auth.Check(right, "10.0.0.1", t0).role, Role::kRead);
  for (int i = 0; i < 3; ++i) {
    const cli::AuthDecision d = auth.Check("Bearer guess-number-" + std::to_string(i), "10.0.0.1",
                                           t0 + std::chrono::seconds(i));
    EXPECT_EQ(d.status, 401);
    EXPECT_TRUE(d.failed_attempt);
    EXPECT_EQ(d.error, "the token is not valid on this server");
  }
  // The fourth attempt, even with the right token, is refused until 60 s after the first.
  cli::AuthDecision d = auth.Check(right, "10.0.0.1", t0 + std::chrono::seconds(10));
  EXPECT_EQ(d.status, 429);
  EXPECT_EQ(d.retry_after_seconds, 50);
  EXPECT_EQ(d.error, "too many failed attempts from 10.0.0.1: try again in 50 s");
  // Another address is not affected.
  EXPECT_EQ(auth.Check(right, "10.0.0.2", t0 + std::chrono::seconds(10)).role, Role::kRead);
  d = auth.Check(right, "10.0.0.1", t0 + std::chrono::seconds(60));
  EXPECT_EQ(d.status, 200);
  EXPECT_EQ(d.role, Role::kRead);
  // Not `Bearer`: a failed attempt with its own message.
  d = auth.Check(std::string("Basic ") + kReadToken, "10.0.0.3", t0);
  EXPECT_EQ(d.status, 401);
  EXPECT_EQ(d.error, "the Authorization header must be `Bearer TOKEN`");
}

TEST(AuthenticatorTest, ReplaceRevokes) {
  cli::Authenticator auth(Tokens(), Role::kNone);
  EXPECT_EQ(auth.Check(std::string("Bearer ") + kReadToken, "a").role, Role::kRead);
  auth.Replace(cli::TokenTable::Parse(std::string(kWriteToken) + " write\n", "t").value());
  EXPECT_EQ(auth.Check(std::string("Bearer ") + kReadToken, "a").status, 401);
  EXPECT_EQ(auth.Check(std::string("Bearer ") + kWriteToken, "a").role, Role::kWrite);
  EXPECT_EQ(auth.token_count(), 1u);
}

class WebTeamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    demo_ = cli::MakeDemoMotions(1, 1);
    path_ = dir_ / "demo.mocapdb";
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, demo_, false, &archive_));
    web_ = dir_ / "web";
    std::filesystem::create_directories(web_);
    std::ofstream(web_ / "index.html") << "<!doctype html><title>mocapdb</title>";
  }
  // The ids in the archive, read by a connection of its own.
  std::vector<int64_t> StoredIds() {
    Result<search::SearchSession> session = testing::OpenReadOnlySession(path_);
    EXPECT_TRUE(session.ok());
    std::vector<int64_t> ids;
    if (!session.ok()) return ids;
    Result<std::vector<MotionInfo>> listed = session->archive().List("");
    EXPECT_TRUE(listed.ok());
    if (listed.ok()) {
      for (const MotionInfo& m : *listed) ids.push_back(m.id);
    }
    return ids;
  }
  std::string Bvh() const {
    const Motion& m = demo_.front().motion;
    return WriteBvh(m, 0, m.frame_count - 1);
  }

  std::vector<cli::DemoMotion> demo_;
  mocapdb::testing::TempDir dir_;
  std::filesystem::path path_, web_;
  testing::DemoArchive archive_;
};

httplib::Headers Bearer(const std::string& token) { return {{"Authorization", "Bearer " + token}}; }

TEST_F(WebTeamTest, TokensRolesAndRefusalsLeaveTheArchiveAlone) {
  cli::WebApiOptions api_options;
  api_options.writable = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api,
                               cli::WebApi::Open(path_, api_options));
  cli::Authenticator auth(Tokens(), Role::kNone);
  std::vector<std::string> log;
  std::mutex log_mu;
  cli::WebServerOptions options;
  options.port = 0;
  options.web_dir = web_;
  options.auth = &auth;
  options.log = [&](const std::string& line) {
    std::lock_guard<std::mutex> lock(log_mu);
    log.push_back(line);
  };
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> server,
                               cli::WebServer::Start(api.get(), options));
  httplib::Client client = mocapdb::testing::LocalClient(server->port());
  const std::vector<int64_t> before = StoredIds();

  // The page itself needs no token (it asks for one), and carries the browser headers.
  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_THAT(page->get_header_value("Content-Security-Policy"),
              HasSubstr("default-src 'none'; script-src 'self'"));
  EXPECT_THAT(page->get_header_value("Content-Security-Policy"),
              HasSubstr("frame-ancestors 'none'"));
  EXPECT_FALSE(page->has_header("Set-Cookie"));

  // The upload (a read) with the read token.
  auto upload = client.Post("/api/uploads?name=clip.bvh", Bearer(kReadToken), Bvh(),
                            "application/octet-stream");
  ASSERT_TRUE(upload);
  ASSERT_EQ(upload->status, 200) << upload->body;
  const std::string u = json::parse(upload->body)["upload"];
  const std::string import_path = "/api/uploads/" + u + "/import";

  // No token, a wrong token, a read token on the write endpoint.
  auto none = client.Post(import_path, "{}", "application/json");
  ASSERT_TRUE(none);
  EXPECT_EQ(none->status, 401);
  EXPECT_EQ(ErrorOf(none->body),
            "this server needs a token: send the header Authorization: Bearer TOKEN");
  EXPECT_EQ(none->get_header_value("WWW-Authenticate"), "Bearer realm=\"mocapdb\"");
  auto wrong =
      client.Post(import_path, Bearer("not-a-token-of-this-server"), "{}", "application/json");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 401);
  EXPECT_EQ(ErrorOf(wrong->body), "the token is not valid on this server");
  auto read_only = client.Post(import_path, Bearer(kReadToken), "{}", "application/json");
  ASSERT_TRUE(read_only);
  EXPECT_EQ(read_only->status, 403);
  EXPECT_EQ(ErrorOf(read_only->body),
            "POST " + import_path + " needs the write role; this request has read");
  // Accepting a suggested label is a write too (cli/web_labels_api.h).
  const std::string accept_path = "/api/motions/1/suggested_labels/mood/accept";
  auto accept = client.Post(accept_path, Bearer(kReadToken), "", "application/json");
  ASSERT_TRUE(accept);
  EXPECT_EQ(accept->status, 403);
  EXPECT_EQ(ErrorOf(accept->body),
            "POST " + accept_path + " needs the write role; this request has read");
  auto listing = client.Get("/api/motions", Bearer("not-a-token-of-this-server"));
  ASSERT_TRUE(listing);
  EXPECT_EQ(listing->status, 401);
  EXPECT_EQ(StoredIds(), before);  // nothing changed

  // The write token imports; the read sessions see the motion (reopened after the write).
  auto imported =
      client.Post(import_path, Bearer(kWriteToken),
                  R"({"labels": {"content": "walk", "style": "team"}})", "application/json");
  ASSERT_TRUE(imported);
  ASSERT_EQ(imported->status, 200) << imported->body;
  const json put = json::parse(imported->body);
  EXPECT_EQ(put["status"], "inserted");
  std::vector<int64_t> after = before;
  after.push_back(put["id"].get<int64_t>());
  EXPECT_EQ(StoredIds(), after);
  auto archive = client.Get("/api/archive", Bearer(kReadToken));
  ASSERT_TRUE(archive);
  EXPECT_EQ(json::parse(archive->body)["motions"], after.size());
  auto found = client.Get("/api/motions?where=style%20%3D%20%27team%27", Bearer(kReadToken));
  ASSERT_TRUE(found);
  EXPECT_EQ(json::parse(found->body)["count"], 1);
  server->Stop();
  // One log line per request, in the common format with the role as the user; no token.
  std::string all;
  for (const std::string& line : log) all += line + "\n";
  EXPECT_THAT(all, HasSubstr("127.0.0.1 - - ["));
  EXPECT_THAT(all, HasSubstr("\"POST " + import_path + " HTTP/1.1\" 401 "));
  EXPECT_THAT(all, HasSubstr("127.0.0.1 - read ["));
  EXPECT_THAT(all, HasSubstr("\"POST " + import_path + " HTTP/1.1\" 403 "));
  EXPECT_THAT(all, HasSubstr("127.0.0.1 - write ["));
  EXPECT_THAT(all, HasSubstr("mocapdb: auth: 127.0.0.1: the token is not valid on this server"));
  EXPECT_THAT(all, Not(HasSubstr(kReadToken)));
  EXPECT_THAT(all, Not(HasSubstr(kWriteToken)));
  EXPECT_THAT(all, Not(HasSubstr("not-a-token-of-this-server")));
}

TEST_F(WebTeamTest, CorsOnlyForTheConfiguredOrigin) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api, cli::WebApi::Open(path_, {}));
  cli::WebServerOptions options;
  options.port = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> plain,
                               cli::WebServer::Start(api.get(), options));
  httplib::Client client = mocapdb::testing::LocalClient(plain->port());
  auto r = client.Get("/api/archive", {{"Origin", "https://tools.example"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_FALSE(r->has_header("Access-Control-Allow-Origin"));
  plain->Stop();

  options.cors_origin = "https://tools.example";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> cors,
                               cli::WebServer::Start(api.get(), options));
  httplib::Client cors_client = mocapdb::testing::LocalClient(cors->port());
  r = cors_client.Get("/api/archive", {{"Origin", "https://tools.example"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->get_header_value("Access-Control-Allow-Origin"), "https://tools.example");
  r = cors_client.Get("/api/archive", {{"Origin", "https://elsewhere.example"}});
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->has_header("Access-Control-Allow-Origin"));
  r = cors_client.Options("/api/query", {{"Origin", "https://tools.example"},
                                         {"Access-Control-Request-Method", "POST"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 204);
  EXPECT_EQ(r->get_header_value("Access-Control-Allow-Headers"), "Authorization, Content-Type");
}

TEST_F(WebTeamTest, AHeldQuerySessionLeavesListingsFreeAndQueriesWaitOnlyToTheLimit) {
  cli::WebApiOptions options;
  options.sessions.query_sessions = 1;
  options.sessions.browse_sessions = 1;
  options.max_request_seconds = 0.3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api, cli::WebApi::Open(path_, options));
  const int64_t walk = archive_.ids.at("demo_walk_normal_001");
  const std::string query = json({{"query", {{"id", walk}}}, {"k", 3}}).dump();
  ASSERT_EQ(api->Query(query).status, 200);
  {
    // A slow query holds the only query session.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        cli::SessionPool::Lease held,
        api->pool().Acquire(cli::SessionPool::Lane::kQuery, api->Deadline()));
    const auto start = std::chrono::steady_clock::now();
    const cli::ApiResponse listing = api->Motions("", 5, 0);
    EXPECT_EQ(listing.status, 200);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(250));
    const cli::ApiResponse waited = api->Query(query);
    EXPECT_EQ(waited.status, 503);
    EXPECT_EQ(waited.body["error"],
              "server: all 1 query sessions stayed busy until the request's time limit");
    EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(300));
  }
  EXPECT_EQ(api->Query(query).status, 200);  // released
}

TEST_F(WebTeamTest, TimeAndFrameLimits) {
  cli::WebApiOptions options;
  options.max_request_seconds = 1e-9;  // over before the rerank's first batch
  options.max_query_frames = 50;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api, cli::WebApi::Open(path_, options));
  const int64_t walk = archive_.ids.at("demo_walk_normal_001");
  cli::ApiResponse r = api->Query(json({{"query", {{"id", walk}}}, {"frames", "0:39"}}).dump());
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(r.body["error"],
            "query: cancelled after this server's limit of 1e-09 s per request "
            "(--max-query-seconds); narrow it with \"where\", a smaller \"frames\" range or "
            "fewer \"candidates\"");
  r = api->Query(json({{"query", {{"id", walk}}}}).dump());
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.body["error"],
            "query: 93 frames; this server takes queries of at most 50 frames "
            "(--max-query-frames): pick a range with \"frames\"");
}

// Queries from many threads at once on both backends: each answer equals the sequential one.
class WebPoolBackendsTest : public ::testing::TestWithParam<ArchiveKind> {};

TEST_P(WebPoolBackendsTest, ConcurrentQueriesEqualSequentialOnes) {
  testing::TestArchive store(GetParam());
  MOCAPDB_REQUIRE_TEST_ARCHIVE(store);
  testing::TempDir dir;
  const std::string q = testing::ShellQuote(kMocapdb);
  ASSERT_EQ(testing::RunCommand(q + " demo-data " + (dir / "bvh")).exit_code, 0);
  const testing::CommandResult imported =
      testing::RunCommand(q + " import " + testing::ShellQuote(store.location()) + " " +
                          (dir / "bvh") + " --labels '{dataset}_{content}_{style}_{take}'");
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  cli::WebApiOptions options;
  options.sessions.query_sessions = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebApi> api,
                               cli::WebApi::Open(store.location(), options));
  std::vector<std::string> queries;
  std::vector<json> expected;
  for (int id = 1; id <= 8; ++id) {
    for (const char* measure : {"altk", "dtw"}) {
      queries.push_back(json({{"query", {{"id", id}}}, {"k", 5}, {"measure", measure}}).dump());
      json answer = api->Query(queries.back()).body;
      ASSERT_TRUE(answer.contains("results")) << answer.dump();
      answer.erase("timing");
      expected.push_back(std::move(answer));
    }
  }
  const json listing = api->Motions("", 0, 0).body;
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = t; i < queries.size(); i += 2) {
        json answer = api->Query(queries[i]).body;
        answer.erase("timing");
        if (answer != expected[i]) ++mismatches;
        if (api->Motions("", 0, 0).body != listing) ++mismatches;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches.load(), 0);
}

INSTANTIATE_TEST_SUITE_P(Backends, WebPoolBackendsTest, testing::BothBackends(),
                         testing::BackendName);

// Starts `mocapdb` with its standard error in a file; returns the pid.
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

// Waits (up to 60 s: sanitizer builds start slowly) for `text` in the file `log`.
bool WaitForLog(const std::string& log, const std::string& text) {
  for (int i = 0; i < 600; ++i) {
    if (testing::ReadWholeFile(log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

// The port in "mocapdb: serving ... on http(s)://127.0.0.1:PORT/".
int AnnouncedPort(const std::string& log) {
  if (!WaitForLog(log, "127.0.0.1:")) return 0;
  const std::string text = testing::ReadWholeFile(log);
  return std::atoi(text.c_str() + text.find("127.0.0.1:") + 10);
}

void StopServer(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST_F(WebTeamTest, TheExecutableRefusesANetworkAddressWithoutTokens) {
  const testing::CommandResult r = testing::RunCommand(testing::ShellQuote(kMocapdb) + " serve " +
                                                       path_.string() + " --host 0.0.0.0 --port 0");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("--host 0.0.0.0: a server on an address other than the loopback "
                               "needs --tokens FILE"));
  const std::string bad = dir_ / "bad-tokens.txt";
  std::ofstream(bad) << "tooshort read\n";
  const testing::CommandResult t = testing::RunCommand(testing::ShellQuote(kMocapdb) + " serve " +
                                                       path_.string() + " --tokens " + bad);
  EXPECT_EQ(t.exit_code, 3);
  EXPECT_THAT(t.err, HasSubstr("bad-tokens.txt:1: a clear token needs at least 16 characters"));
}

TEST_F(WebTeamTest, SighupRevokesAToken) {
  const std::string tokens = dir_ / "tokens.txt";
  std::ofstream(tokens) << kReadToken << " read\n" << kWriteToken << " write\n";
  const std::string log = dir_ / "serve.log";
  const pid_t pid =
      Spawn({kMocapdb, "serve", path_.string(), "--port", "0", "--tokens", tokens}, log);
  ASSERT_GT(pid, 0);
  const int port = AnnouncedPort(log);
  ASSERT_GT(port, 0) << testing::ReadWholeFile(log);
  EXPECT_THAT(testing::ReadWholeFile(log), HasSubstr("(read-only, 2 tokens)"));
  httplib::Client client = mocapdb::testing::LocalClient(port);
  auto before = client.Get("/api/archive", Bearer(kReadToken));
  ASSERT_TRUE(before);
  EXPECT_EQ(before->status, 200);
  std::ofstream(tokens, std::ios::trunc) << kWriteToken << " write\n";
  ASSERT_EQ(kill(pid, SIGHUP), 0);
  ASSERT_TRUE(WaitForLog(log, "tokens reloaded from " + tokens + ": 1 tokens"))
      << testing::ReadWholeFile(log);
  auto revoked = client.Get("/api/archive", Bearer(kReadToken));
  ASSERT_TRUE(revoked);
  EXPECT_EQ(revoked->status, 401);
  EXPECT_EQ(ErrorOf(revoked->body), "the token is not valid on this server");
  auto kept = client.Get("/api/archive", Bearer(kWriteToken));
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->status, 200);
  // A broken file keeps the tokens in use.
  std::ofstream(tokens, std::ios::trunc) << kWriteToken << " admin\n";
  ASSERT_EQ(kill(pid, SIGHUP), 0);
  ASSERT_TRUE(WaitForLog(log, "tokens not reloaded, the 1 in use stay"));
  kept = client.Get("/api/archive", Bearer(kWriteToken));
  ASSERT_TRUE(kept);
  EXPECT_EQ(kept->status, 200);
  StopServer(pid);
  const std::string text = testing::ReadWholeFile(log);
  EXPECT_THAT(text, HasSubstr("\"GET /api/archive HTTP/1.1\" 401 "));
  EXPECT_THAT(text, Not(HasSubstr(kReadToken)));
  EXPECT_THAT(text, Not(HasSubstr(kWriteToken)));
}

TEST_F(WebTeamTest, HttpsWithACertificateMadeHereAndPlainHttpRefused) {
  const std::string cert = dir_ / "cert.pem", key = dir_ / "key.pem";
  const testing::CommandResult made = testing::RunCommand(
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -addext "
      "subjectAltName=IP:127.0.0.1,DNS:localhost -keyout " +
      key + " -out " + cert);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string tokens = dir_ / "tokens.txt";
  std::ofstream(tokens) << kReadToken << " read\n";
  const std::string log = dir_ / "serve.log";
  const pid_t pid = Spawn({kMocapdb, "serve", path_.string(), "--port", "0", "--tokens", tokens,
                           "--tls-cert", cert, "--tls-key", key},
                          log);
  ASSERT_GT(pid, 0);
  const int port = AnnouncedPort(log);
  ASSERT_GT(port, 0) << testing::ReadWholeFile(log);
  EXPECT_THAT(testing::ReadWholeFile(log), HasSubstr("on https://127.0.0.1:"));
  httplib::SSLClient tls("127.0.0.1", port);
  tls.set_ca_cert_path(cert.c_str());
  tls.enable_server_certificate_verification(true);
  auto r = tls.Get("/api/archive", Bearer(kReadToken));
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(json::parse(r->body)["motions"], demo_.size());
  r = tls.Get("/api/archive");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  // Plain HTTP to the HTTPS port: the handshake fails, no HTTP answer.
  httplib::Client plain("127.0.0.1", port);
  plain.set_read_timeout(5, 0);
  EXPECT_FALSE(plain.Get("/api/archive", Bearer(kReadToken)));
  StopServer(pid);
  // A key that does not match is refused at start.
  const std::string other_key = dir_ / "other.pem";
  ASSERT_EQ(testing::RunCommand("openssl genrsa -out " + other_key + " 2048").exit_code, 0);
  const testing::CommandResult mismatch =
      testing::RunCommand(testing::ShellQuote(kMocapdb) + " serve " + path_.string() +
                          " --port 0 --tls-cert " + cert + " --tls-key " + other_key);
  EXPECT_NE(mismatch.exit_code, 0);
  EXPECT_THAT(mismatch.err, HasSubstr("cannot load the certificate or its key"));
}

}  // namespace
}  // namespace mocapdb
