// File: cli/web_server.h
//
// The HTTP side of `mocapdb serve`: cpp-httplib (Debian's libcpp-httplib) routes the requests of
// cli/web_api.h to a WebApi and serves the front end's files (web/, built into a folder by
// npm and esbuild at build time) from `web_dir`. Only this file's .cc includes httplib.h.
//
// Hardening: binds to 127.0.0.1 unless told otherwise; on a loopback address it answers only
// requests whose Host header names the loopback (so a web page elsewhere cannot reach it through
// DNS rebinding); request bodies above the upload limit get 413 before they are read whole;
// responses carry X-Content-Type-Options: nosniff and no CORS headers (same origin only).
//
// Thread safety: Start returns once the socket listens; requests run on httplib's thread pool
// (WebApi serialises them). Stop (or the destructor) ends the listener and joins its thread.
#ifndef MOCAPDB_CLI_WEB_SERVER_H_
#define MOCAPDB_CLI_WEB_SERVER_H_

#include <filesystem>
#include <memory>
#include <string>

#include "cli/web_api.h"

namespace mocapdb::cli {

struct WebServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (WebServer::port() tells which)
  // Folder holding index.html and the bundle; empty: the API only (GET / explains why).
  std::filesystem::path web_dir;
};

class WebServer {
 public:
  // Binds and starts listening on a thread of its own. IOError "127.0.0.1:8080: cannot listen
  // (address in use?)" when the socket cannot be bound.
  static Result<std::unique_ptr<WebServer>> Start(WebApi* api, const WebServerOptions& options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const;
  std::string url() const;  // "http://127.0.0.1:PORT/"
  // Stops listening and waits for the listener thread. Idempotent.
  void Stop();
  // Blocks until the listener ends (after Stop from another thread, or an error).
  void Wait();

 private:
  struct Impl;
  explicit WebServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The front end's folder: `flag` when given; else $MOCAPDB_WEB_DIR; else
// <executable's folder>/../share/mocapdb/web (an installed tree); else the build tree's web/
// folder compiled in. The first that holds index.html; empty when none does.
std::filesystem::path FindWebDir(const std::string& flag);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_WEB_SERVER_H_
