// `mocapdb serve DB`: the browser view. Opens the archive (read-only unless --write), starts the
// HTTP server of cli/web_server.h and waits for SIGINT or SIGTERM, taken by sigwait on this
// thread (blocked before any thread starts, so no request thread ever receives them).
#include <signal.h>

#include <cmath>
#include <cstdio>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/web_api.h"
#include "cli/web_server.h"
#include "storage/archive.h"

namespace mocapdb::cli {

int RunServe(const ServeOptions& options) {
  if (options.port < 0 || options.port > 65535) {
    PrintError("--port " + std::to_string(options.port) + ": must be 0..65535");
    return kExitInvalidArgument;
  }
  if (!(options.max_upload_mb > 0) || options.max_upload_mb > 4096) {
    PrintError("--max-upload-mb: must be in (0, 4096]");
    return kExitInvalidArgument;
  }
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  WebApiOptions api_options;
  api_options.writable = options.write;
  api_options.max_upload_bytes = static_cast<size_t>(std::llround(options.max_upload_mb * 1048576));
  Result<std::unique_ptr<WebApi>> api = WebApi::Open(options.archive, api_options);
  if (!api.ok()) return Fail(api.status());
  WebServerOptions server_options;
  server_options.host = options.host;
  server_options.port = options.port;
  server_options.web_dir = FindWebDir(options.web_dir);
  if (server_options.web_dir.empty()) {
    PrintError(
        "warning: the front end is not built (no web folder found): serving the JSON "
        "API only; pass --web DIR");
  }
  Result<std::unique_ptr<WebServer>> server = WebServer::Start(api->get(), server_options);
  if (!server.ok()) return Fail(server.status());
  std::fprintf(stderr, "mocapdb: serving %s on %s%s\n", ArchiveDisplayName(options.archive).c_str(),
               (*server)->url().c_str(), options.write ? " (writable)" : " (read-only)");
  std::fflush(stderr);
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  (*server)->Stop();
  std::fprintf(stderr, "mocapdb: stopped serving\n");
  return kExitOk;
}

}  // namespace mocapdb::cli
