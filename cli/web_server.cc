// The HTTP layer of `mocapdb serve`: see web_server.h.
#include "cli/web_server.h"

#include <httplib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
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

int64_t ToInt(const std::string& text, int64_t fallback) {
  if (text.empty()) return fallback;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  return end != nullptr && *end == '\0' ? v : fallback;
}

bool IsLoopbackHost(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host == "[::1]";
}

// The Host header without its port.
std::string HostName(const std::string& header) {
  if (!header.empty() && header.front() == '[') return header.substr(0, header.find(']') + 1);
  return header.substr(0, header.find(':'));
}

}  // namespace

struct WebServer::Impl {
  httplib::Server server;
  std::thread thread;
  std::atomic<bool> listener_done{false};
  std::string host;
  int port = 0;
};

WebServer::WebServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WebServer::~WebServer() { Stop(); }

int WebServer::port() const { return impl_->port; }

std::string WebServer::url() const {
  return "http://" + impl_->host + ":" + std::to_string(impl_->port) + "/";
}

void WebServer::Stop() {
  impl_->server.stop();
  Wait();
}

void WebServer::Wait() {
  if (impl_->thread.joinable()) impl_->thread.join();
}

Result<std::unique_ptr<WebServer>> WebServer::Start(WebApi* api, const WebServerOptions& options) {
  auto impl = std::make_unique<Impl>();
  httplib::Server& s = impl->server;
  const bool loopback = IsLoopbackHost(options.host);
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which would let a second server
  // (or another program) bind the same port instead of failing with "address in use".
  s.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  s.set_payload_max_length(api->max_upload_bytes() + 1);
  s.set_default_headers({{"X-Content-Type-Options", "nosniff"}, {"Cache-Control", "no-store"}});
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
  s.set_pre_routing_handler([loopback](const httplib::Request& req, httplib::Response& res) {
    if (loopback && !IsLoopbackHost(HostName(req.get_header_value("Host")))) {
      Send({403, {{"error", "this server answers only requests addressed to the loopback"}}}, res);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });

  s.Get("/api/archive",
        [api](const httplib::Request&, httplib::Response& res) { Send(api->Archive(), res); });
  s.Get("/api/motions", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->Motions(req.get_param_value("where"), ToInt(req.get_param_value("limit"), 0),
                      ToInt(req.get_param_value("offset"), 0)),
         res);
  });
  s.Get(R"(/api/motions/(\d+))", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->Motion(ToInt(req.matches[1], 0)), res);
  });
  s.Get(R"(/api/motions/(\d+)/poses)", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->StoredPoses(ToInt(req.matches[1], 0)), res);
  });
  s.Get(R"(/api/uploads/(u\d+)/poses)", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->UploadPoses(req.matches[1].str()), res);
  });
  s.Post("/api/uploads", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->Upload(req.body, req.get_param_value("name")), res);
  });
  s.Post(R"(/api/uploads/(u\d+)/import)",
         [api](const httplib::Request& req, httplib::Response& res) {
           Send(api->ImportUpload(req.matches[1].str(), req.body), res);
         });
  s.Post("/api/query", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->Query(req.body), res);
  });
  s.Post("/api/compare", [api](const httplib::Request& req, httplib::Response& res) {
    Send(api->Compare(req.body), res);
  });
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
    } else if (req.path.rfind("/api/", 0) == 0 || res.status != 404) {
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
    raw->server.listen_after_bind();
    raw->listener_done = true;
  });
  // httplib's stop() does nothing before the listener runs: wait for it, so that a Stop right
  // after Start cannot leave the thread blocked in accept().
  while (!raw->server.is_running() && !raw->listener_done)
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
