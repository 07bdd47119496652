// The HTTP layer of `mocapdb serve`: see web_server.h.
#include "cli/web_server.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <thread>
#include <utility>

namespace mocapdb::cli {
namespace {

void Send(const ApiResponse& response, httplib::Response& res) {
  res.status = response.status;
  // Names from files may hold bytes that are not UTF-8: replaced, never an exception.
  res.set_content(response.body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                  "application/json");
}

// The Host header without its port.
std::string HostName(const std::string& header) {
  if (!header.empty() && header.front() == '[') return header.substr(0, header.find(']') + 1);
  return header.substr(0, header.find(':'));
}

// What the pre-routing handler learnt about the request this thread serves (httplib runs the
// pre-routing handler, the route's handler and the logger of one request on one thread).
struct RequestState {
  bool started = false;
  std::chrono::steady_clock::time_point start;
  Role role = Role::kNone;
};
thread_local RequestState current_request;

constexpr const char* kContentSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

std::string LogLine(const httplib::Request& req, const httplib::Response& res) {
  const RequestState& state = current_request;
  const double ms = state.started ? std::chrono::duration<double, std::milli>(
                                        std::chrono::steady_clock::now() - state.start)
                                        .count()
                                  : 0.0;
  char when[64];
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(when, sizeof when, "%d/%b/%Y:%H:%M:%S +0000", &utc);
  const std::string role =
      state.role == Role::kNone ? std::string("-") : std::string(RoleName(state.role));
  char tail[96];
  std::snprintf(tail, sizeof tail, " %d %zu %.1fms", res.status, res.body.size(), ms);
  // The path only: no query string (filters are the user's data), never a header.
  std::string path = req.path;
  for (char& c : path) {
    if (c == '"' || c < 0x20) c = '_';
  }
  return req.remote_addr + " - " + role + " [" + when + "] \"" + req.method + " " + path + " " +
         req.version + "\"" + tail;
}

}  // namespace

bool IsLoopbackAddress(const std::string& host) {
  if (host == "localhost" || host == "::1" || host == "[::1]") return true;
  // An IPv4 address in 127.0.0.0/8, parsed strictly: a name such as "127.example.com" is not one.
  in_addr address{};
  return inet_pton(AF_INET, host.c_str(), &address) == 1 && (ntohl(address.s_addr) >> 24) == 127;
}

struct WebServer::Impl {
  std::unique_ptr<httplib::Server> server;
  std::thread thread;
  std::atomic<bool> listener_done{false};
  std::string host;
  bool tls = false;
  int port = 0;
};

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WebServer::~WebServer() { Stop(); }

int WebServer::port() const { return impl_->port; }

std::string WebServer::url() const {
  return std::string(impl_->tls ? "https://" : "http://") + impl_->host + ":" +
         std::to_string(impl_->port) + "/";
}

void WebServer::Stop() {
  impl_->server->stop();
  Wait();
}

void WebServer::Wait() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

Result<std::unique_ptr<WebServer>> WebServer::Start(WebApi* api, const WebServerOptions& options) {
  auto impl = std::make_unique<Impl>();
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    return Status::InvalidArgument("--tls-cert", "HTTPS needs both --tls-cert and --tls-key");
  }
  if (!options.tls_cert.empty()) {
    auto ssl =
        std::make_unique<httplib::SSLServer>(options.tls_cert.c_str(), options.tls_key.c_str());
    if (!ssl->is_valid()) {
      return Status::IOError(options.tls_cert + ", " + options.tls_key,
                             "cannot load the certificate or its key (PEM files that match?)");
    }
    impl->server = std::move(ssl);
    impl->tls = true;
  } else {
    impl->server = std::make_unique<httplib::Server>();
  }
  httplib::Server& s = *impl->server;
  const bool loopback = IsLoopbackAddress(options.host);
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which would let a second server
  // (or another program) bind the same port instead of failing with "address in use".
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  // Small JSON answers leave at once (no 40 ms wait for Nagle's algorithm and delayed ACKs).
  s.set_tcp_nodelay(true);
  // A page or a script sends many requests on one connection (httplib's default closes it after
  // 5, and a request sent as it closes finds no answer).
  s.set_keep_alive_max_count(1000);
  const int threads = std::max(1, options.threads);
  s.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s.set_payload_max_length(api->max_upload_bytes() + 1);
  s.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                         {"Cache-Control", "no-store"},
                         {"Content-Security-Policy", kContentSecurityPolicy},
                         {"Referrer-Policy", "no-referrer"},
                         {"X-Frame-Options", "DENY"}});
  for (const auto& [ext, mime] : std::initializer_list<std::pair<const char*, const char*>>{
           {"js", "text/javascript"},
           {"mjs", "text/javascript"},
           {"css", "text/css"},
           {"html", "text/html; charset=utf-8"},
           {"json", "application/json"},
           {"svg", "image/svg+xml"},
           {"png", "image/png"}}) {
    s.set_file_extension_and_mimetype_mapping(ext, mime);
  }
  Authenticator* auth = options.auth;
  const std::string cors = options.cors_origin;
  const auto log = options.log;
  s.set_pre_routing_handler([loopback, auth, cors, log](const httplib::Request& req,
                                                        httplib::Response& res) {
    current_request = RequestState{true, std::chrono::steady_clock::now(), Role::kNone};
    if (loopback && !IsLoopbackAddress(HostName(req.get_header_value("Host")))) {
      Send({403, {{"error", "this server answers only requests addressed to the loopback"}}}, res);
      return httplib::Server::HandlerResponse::Handled;
    }
    const bool cross_origin = !cors.empty() && req.get_header_value("Origin") == cors;
    if (cross_origin) {
      res.set_header("Access-Control-Allow-Origin", cors);
      res.set_header("Vary", "Origin");
      if (req.method == "OPTIONS") {
        res.set_header("Access-Control-Allow-Methods", "GET, POST");
        res.set_header("Access-Control-Allow-Headers", "Authorization, Content-Type");
        res.set_header("Access-Control-Max-Age", "600");
        res.status = 204;
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    if (req.path.rfind("/api/", 0) != 0) return httplib::Server::HandlerResponse::Unhandled;
    if (auth == nullptr) {
      current_request.role = Role::kWrite;
      return httplib::Server::HandlerResponse::Unhandled;
    }
    const AuthDecision decision =
        auth->Check(req.get_header_value("Authorization"), req.remote_addr);
    if (decision.status == 200) {
      current_request.role = decision.role;
      return httplib::Server::HandlerResponse::Unhandled;
    }
    if (decision.failed_attempt && log) {
      log("mocapdb: auth: " + req.remote_addr + ": " + decision.error);
    }
    if (decision.status == 401) res.set_header("WWW-Authenticate", "Bearer realm=\"mocapdb\"");
    if (decision.status == 429) {
      res.set_header("Retry-After", std::to_string(decision.retry_after_seconds));
    }
    Send({decision.status, {{"error", decision.error}}}, res);
    return httplib::Server::HandlerResponse::Handled;
  });
  if (log) {
    s.set_logger([log](const httplib::Request& req, const httplib::Response& res) {
      log(LogLine(req, res));
      current_request = RequestState{};
    });
  } else {
    s.set_logger([](const httplib::Request&, const httplib::Response&) {
      current_request = RequestState{};
    });
  }

  for (ApiRoute& route : ApiRoutes()) {
    auto handler = [api, route](const httplib::Request& req, httplib::Response& res) {
      const Role role = current_request.role;
      if (static_cast<int>(role) < static_cast<int>(route.role)) {
        Send({403,
              {{"error", req.method + " " + req.path + " needs the " +
                             std::string(RoleName(route.role)) + " role; this request has " +
                             std::string(RoleName(role))}}},
             res);
        return;
      }
      ApiRequest request;
      request.body = req.body;
      request.param = [&req](const std::string& name) { return req.get_param_value(name.c_str()); };
      for (size_t i = 1; i < req.matches.size(); ++i) request.captures.push_back(req.matches[i]);
      request.role = role;
      Send(route.handle(*api, request), res);
    };
    if (route.method == "GET") {
      s.Get(route.pattern, handler);
    } else {
      s.Post(route.pattern, handler);
    }
  }
  const std::filesystem::path web_dir = options.web_dir;
  s.set_error_handler([web_dir](const httplib::Request& req, httplib::Response& res) {
    // Only rewrite httplib's bare errors; API answers already carry their JSON.
    if (!res.body.empty()) return;
    if (res.status == 413) {
      // httplib also refuses form-encoded bodies above 8 KB (it would parse them as fields).
      const bool form = req.get_header_value("Content-Type") == "application/x-www-form-urlencoded";
      Send({413,
            {{"error", form ? "a form-encoded body above 8 KB is refused: send the file as "
                              "application/octet-stream"
                            : "request body larger than the upload limit"}}},
           res);
    } else if (res.status != 404) {
      Send({res.status,
            {{"error", req.method + " " + req.path + ": bad request (HTTP " +
                           std::to_string(res.status) + ")"}}},
           res);
    } else if (req.path.rfind("/api/", 0) == 0) {
      Send({res.status, {{"error", req.method + " " + req.path + ": no such endpoint"}}}, res);
    } else if (web_dir.empty()) {
      res.status = 503;
      res.set_content(
          "mocapdb serve: the front end is not built (no web folder found); the JSON API is at "
          "/api/. Build with npm installed, or pass --web DIR.\n",
          "text/plain");
    }
  });
  if (!web_dir.empty() && !s.set_mount_point("/", web_dir.string())) {
    return Status::NotFound(web_dir.string(), "the front end's folder does not exist");
  }

  impl->host = options.host;
  if (options.port == 0) {
    impl->port = s.bind_to_any_port(options.host);
  } else {
    impl->port = s.bind_to_port(options.host, options.port) ? options.port : -1;
  }
  if (impl->port <= 0) {
    return Status::IOError(options.host + ":" + std::to_string(options.port),
                           "cannot listen (address in use, or not an address of this machine?)");
  }
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] {
    raw->server->listen_after_bind();
    raw->listener_done = true;
  });
  // httplib's stop() does nothing before the listener runs: wait for it, so that a Stop right
  // after Start cannot leave the thread blocked in accept().
  while (!raw->server->is_running() && !raw->listener_done)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return std::unique_ptr<WebServer>(new WebServer(std::move(impl)));
}

std::filesystem::path FindWebDir(const std::string& flag) {
  std::vector<std::filesystem::path> tried;
  if (!flag.empty()) return std::filesystem::path(flag);
  if (const char* env = std::getenv("MOCAPDB_WEB_DIR"); env != nullptr && *env != '\0') {
    tried.emplace_back(env);
  }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) tried.push_back(exe.parent_path() / ".." / "share" / "mocapdb" / "web");
#ifdef MOCAPDB_WEB_BUILD_DIR
  tried.emplace_back(MOCAPDB_WEB_BUILD_DIR);
#endif
  for (const std::filesystem::path& dir : tried) {
    if (std::filesystem::exists(dir / "index.html", ec)) return dir.lexically_normal();
  }
  return {};
}

}  // namespace mocapdb::cli
