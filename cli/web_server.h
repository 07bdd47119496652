// File: cli/web_server.h
//
// The HTTP side of `mocapdb serve`: cpp-httplib (Debian's libcpp-httplib) routes the requests of
// cli/web_api.h to a WebApi and serves the front end's files (web/, built into a folder by
// npm and esbuild at build time) from `web_dir`. Only this file's .cc includes httplib.h.
//
// Hardening: binds to 127.0.0.1 unless told otherwise; on a loopback address it answers only
// requests whose Host header names the loopback (so a web page elsewhere cannot reach it through
// DNS rebinding); request bodies above the upload limit get 413 before they are read whole.
//
// For a team (issue 22): every /api/ request passes the Authenticator (cli/auth.h) before its
// body is read (401 / 429 with a JSON error; the page and its files need no token, so that it
// can ask for one), then its route's role (cli/web_api.h ApiRoutes; 403 below it). HTTPS with
// tls_cert and tls_key (httplib's SSLServer, Debian's OpenSSL): a plain HTTP request to that
// port fails its TLS handshake and is closed. Every response carries a Content-Security-Policy
// (scripts, styles, images and requests from this origin only; no framing), nosniff, no-referrer
// and no-store; no CORS header unless cors_origin names the one origin allowed (then its
// requests, and preflights, get Access-Control-Allow-Origin). The server sets no cookies.
// One log line per request in the Common Log Format with the role as the user and the time
// taken: `127.0.0.1 - read [20/Dec/2026:23:30:00 +0000] "GET /api/motions HTTP/1.1" 200 512 3.1ms`
// (the path without its query string; never a token).
//
// Thread safety: Start returns once the socket listens; requests run on a pool of `threads`
// threads (one per open connection), concurrently (WebApi leases sessions). Stop (or the
// destructor) ends the listener and joins its thread.
#ifndef MOCAPDB_CLI_WEB_SERVER_H_
#define MOCAPDB_CLI_WEB_SERVER_H_

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "cli/auth.h"
#include "cli/web_api.h"

namespace mocapdb::cli {

struct WebServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (WebServer::port() tells which)
  // Folder holding index.html and the bundle; empty: the API only (GET / explains why).
  std::filesystem::path web_dir;
  // Who may do what; null: every request gets the write role (the API still refuses writes on
  // a read-only archive). Not owned; must outlive the server.
  Authenticator* auth = nullptr;
  // PEM files of the certificate (chain) and its key: HTTPS. Both or neither.
  std::string tls_cert, tls_key;
  std::string cors_origin;  // e.g. "https://tools.studio.example"; empty: no CORS headers
  int threads = 64;         // connections served at once (each keeps its thread while open)
  // Receives each request's log line and each failed authentication; null: no log.
  std::function<void(const std::string&)> log;
};

// True for the loopback names and addresses: localhost, 127.0.0.0/8, ::1.
bool IsLoopbackAddress(const std::string& host);

class WebServer {
 public:
  // Binds and starts listening on a thread of its own. IOError "127.0.0.1:8080: cannot listen
  // (address in use?)" when the socket cannot be bound; InvalidArgument "--tls-cert: ..." when
  // only one of tls_cert and tls_key is given, IOError "cert.pem: cannot load the certificate
  // or its key" when OpenSSL cannot use them.
  static Result<std::unique_ptr<WebServer>> Start(WebApi* api, const WebServerOptions& options);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  int port() const;
  std::string url() const;  // "http://127.0.0.1:PORT/" ("https://" with TLS)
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
