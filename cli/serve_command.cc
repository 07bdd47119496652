// `mocapdb serve DB`: the browser view. Opens the archive's session pool (read-only unless
// --write), reads the tokens (--tokens), starts the HTTP(S) server of cli/web_server.h and waits
// for SIGINT or SIGTERM (stop) and SIGHUP (read the tokens file again), taken by sigwait on this
// thread (blocked before any thread starts, so no request thread ever receives them). A host
// other than the loopback without --tokens is refused before anything is opened.
#include <signal.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>

#include "cli/auth.h"
#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/tokens.h"
#include "cli/web_api.h"
#include "cli/web_server.h"
#include "storage/archive.h"

namespace mocapdb::cli {
namespace {

// Log lines from many request threads, one whole line at a time.
void LogLine(const std::string& line) {
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace

int RunServe(const ServeOptions& options) {
  if (options.port < 0 || options.port > 65535) {
    PrintError("--port " + std::to_string(options.port) + ": must be 0..65535");
    return kExitInvalidArgument;
  }
  if (!(options.max_upload_mb > 0) || options.max_upload_mb > 4096) {
    PrintError("--max-upload-mb: must be in (0, 4096]");
    return kExitInvalidArgument;
  }
  if (options.query_sessions < 1 || options.query_sessions > 64 || options.browse_sessions < 1 ||
      options.browse_sessions > 64) {
    PrintError("--query-sessions and --browse-sessions: must be 1..64");
    return kExitInvalidArgument;
  }
  if (!(options.max_query_seconds > 0) || options.max_k < 1 || options.max_query_frames < 2 ||
      options.query_threads < 0) {
    PrintError(
        "--max-query-seconds must be > 0, --max-k >= 1, --max-query-frames >= 2, "
        "--query-threads >= 0");
    return kExitInvalidArgument;
  }
  if (options.tokens.empty() && !IsLoopbackAddress(options.host)) {
    PrintError("--host " + options.host +
               ": a server on an address other than the loopback needs --tokens FILE (lines "
               "`TOKEN ROLE`, role read or write); without it anyone on the network could use "
               "it");
    return kExitInvalidArgument;
  }
  std::optional<TokenTable> tokens;
  if (!options.tokens.empty()) {
    Result<TokenTable> loaded = TokenTable::Load(options.tokens);
    if (!loaded.ok()) return Fail(loaded.status());
    tokens = std::move(loaded).value();
  }
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  WebApiOptions api_options;
  api_options.writable = options.write;
  api_options.max_upload_bytes = static_cast<size_t>(std::llround(options.max_upload_mb * 1048576));
  api_options.max_k = options.max_k;
  api_options.max_query_frames = options.max_query_frames;
  api_options.max_request_seconds = options.max_query_seconds;
  api_options.sessions.query_sessions = options.query_sessions;
  api_options.sessions.browse_sessions = options.browse_sessions;
  api_options.query_threads = options.query_threads;
  Result<std::unique_ptr<WebApi>> api = WebApi::Open(options.archive, api_options);
  if (!api.ok()) return Fail(api.status());
  const size_t token_count = tokens ? tokens->size() : 0;
  Authenticator auth(std::move(tokens), options.write ? Role::kWrite : Role::kRead);
  WebServerOptions server_options;
  server_options.host = options.host;
  server_options.port = options.port;
  server_options.web_dir = FindWebDir(options.web_dir);
  server_options.auth = &auth;
  server_options.tls_cert = options.tls_cert;
  server_options.tls_key = options.tls_key;
  server_options.cors_origin = options.cors_origin;
  server_options.log = [quiet = options.quiet](const std::string& line) {
    // Failed authentications are always logged; request lines unless --no-request-log.
    if (!quiet || line.rfind("mocapdb: ", 0) == 0) LogLine(line);
  };
  if (server_options.web_dir.empty()) {
    PrintError(
        "warning: the front end is not built (no web folder found): serving the JSON "
        "API only; pass --web DIR");
  }
  Result<std::unique_ptr<WebServer>> server = WebServer::Start(api->get(), server_options);
  if (!server.ok()) return Fail(server.status());
  std::string access = options.write ? " (writable" : " (read-only";
  access += token_count > 0 ? ", " + std::to_string(token_count) + " tokens)" : ")";
  std::fprintf(stderr, "mocapdb: serving %s on %s%s\n", ArchiveDisplayName(options.archive).c_str(),
               (*server)->url().c_str(), access.c_str());
  std::fflush(stderr);
  for (;;) {
    int signal_number = 0;
    sigwait(&signals, &signal_number);
    if (signal_number != SIGHUP) break;
    if (options.tokens.empty()) {
      LogLine("mocapdb: SIGHUP: no --tokens file to read again");
      continue;
    }
    Result<TokenTable> reloaded = TokenTable::Load(options.tokens);
    if (!reloaded.ok()) {
      LogLine("mocapdb: tokens not reloaded, the " + std::to_string(auth.token_count()) +
              " in use stay: " + reloaded.status().ToString());
      continue;
    }
    const size_t count = reloaded->size();
    auth.Replace(std::move(reloaded).value());
    LogLine("mocapdb: tokens reloaded from " + options.tokens + ": " + std::to_string(count) +
            " tokens");
  }
  (*server)->Stop();
  std::fprintf(stderr, "mocapdb: stopped serving\n");
  return kExitOk;
}

}  // namespace mocapdb::cli
