// File: cli/web_api.h
//
// The JSON API behind `mocapdb serve` (the browser view of issue 8), as plain functions from a
// request to (HTTP status, JSON body), so that it is tested without sockets and the HTTP layer
// (cli/serve_command.cc) only routes. It answers with what the CLI's commands already compute:
// the archive listing and its --where filter, stored positions for playback, SearchSession
// queries (the same JSON as `mocapdb query --json --path`), and one pair's score, alignment path
// and local matrix (engine/local_matrix.h) for the heat map. Uploaded clips are parsed by the
// same importers as `import`, size-limited, and kept in memory (the oldest dropped beyond
// WebApiOptions::max_uploads); they enter the archive only through POST /api/uploads/U/import
// on a server started with --write.
//
// Endpoints and shapes: README.md "Browser view". Errors are {"error": "<message>"} with 400
// (bad input), 403 (a write on a read-only server), 404 (unknown motion, upload or route), 409
// (the archive needs `mocapdb reindex`), 413 (upload too large), 503 (busy, or over the time
// limit), 500 (damage, I/O).
//
// Many users at once (issue 22): every call leases a session of cli/session_pool.h for its
// duration (queries and comparisons from the query lane, the rest from the browse lane, imports
// from the one writable session), so requests run concurrently and writes one at a time. Limits
// per request (WebApiOptions): k, the cells of a matrix, the query's frames, the upload's bytes,
// and the time: a query still running at max_request_seconds is cancelled (its rerank asks
// QueryOptions::cancelled) and answered 503 with a message, as is a request that waited that
// long for a session.
//
// Routes (ApiRoutes): each endpoint as (method, path pattern, least role, handler), so the HTTP
// layer registers and authorises them all the same way and a new file adds its endpoints with
// a line in ApiRoutes.
//
// Thread safety: every method is thread-safe.
#ifndef MOCAPDB_CLI_WEB_API_H_
#define MOCAPDB_CLI_WEB_API_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "cli/session_pool.h"
#include "cli/tokens.h"
#include "engine/prepare.h"
#include "model/motion.h"
#include "search/search_session.h"

namespace mocapdb::cli {

struct WebApiOptions {
  bool writable = false;                        // --write: uploads may be imported
  size_t max_upload_bytes = 16u * 1024 * 1024;  // larger bodies get 413
  int max_uploads = 16;                         // kept in memory; the oldest is dropped
  int max_k = 1000;                             // a query's k above this is refused
  int max_cells = 1000;                         // a matrix side above this is refused
  int max_query_frames = 20000;                 // a query clip (after "frames") above: 400
  double max_request_seconds = 30;              // a query running longer is cancelled: 503
  SessionPoolOptions sessions;                  // its `writable` is set from `writable`
  // Threads of one query's rerank (QueryOptions::threads; 0 = all cores). 1: each query on its
  // own lower-priority worker (cli/query_workers.h), the query sessions side by side.
  int query_threads = 1;
  int query_nice = 19;  // how much lower the workers' CPU priority is (nice), 0..19
};

struct ApiResponse {
  int status = 200;
  nlohmann::json body;
};

class WebApi;
class QueryWorkers;

// One HTTP request as a route's handler sees it.
struct ApiRequest {
  std::string_view body;
  // A query-string parameter's value; empty when absent.
  std::function<std::string(const std::string&)> param;
  std::vector<std::string> captures;  // the path pattern's groups, in order
  Role role = Role::kWrite;           // what the request's token (or the open server) allows
};

// One endpoint: `pattern` is a regular expression matched against the whole path (httplib's
// syntax); a request whose role is below `role` gets 403 before `handle` runs.
struct ApiRoute {
  std::string method;  // "GET" or "POST"
  std::string pattern;
  Role role = Role::kRead;
  std::function<ApiResponse(WebApi& api, const ApiRequest& request)> handle;
};

// Every endpoint of the API (README.md "Browser view"), in registration order.
std::vector<ApiRoute> ApiRoutes();

// The HTTP status for a failed Status (see the file comment) and the body {"error": message}.
ApiResponse ErrorResponse(const Status& status);

class WebApi {
 public:
  // Opens the session pool on the archive at `path` (its read sessions read-only; one writable
  // session when options.writable). The errors of SessionPool::Open.
  static Result<std::unique_ptr<WebApi>> Open(const std::string& path,
                                              const WebApiOptions& options);
  ~WebApi();

  size_t max_upload_bytes() const { return options_.max_upload_bytes; }
  const WebApiOptions& options() const { return options_; }
  // The sessions, for endpoints defined in other files (ApiRoutes).
  SessionPool& pool() { return *pool_; }
  // The deadline of a request starting now (max_request_seconds).
  SessionPool::Clock::time_point Deadline() const;

  // GET /api/archive: {path, motions, read_only, configuration {id, key}, ready (no reindex
  // needed), labels {key: [distinct values, sorted]}}.
  ApiResponse Archive();
  // GET /api/motions?where=&limit=&offset=: {count (passing where), motions [...]}, each motion
  // as `list --json` gives it. limit <= 0: all.
  ApiResponse Motions(std::string_view where, int64_t limit, int64_t offset);
  // GET /api/motions/ID.
  ApiResponse Motion(int64_t id);
  // GET /api/motions/ID/poses and /api/uploads/U/poses: {name, fps, frames, up ("x"|"y"|"z"),
  // joints [{name, parent}], positions [frames * joints * 3, frame-major; null for a gap]}.
  ApiResponse StoredPoses(int64_t id);
  ApiResponse UploadPoses(std::string_view upload);
  // POST /api/uploads?name=clip.bvh with the file's bytes as the body: {upload, name, format,
  // frames, fps, joints}. 400 with the importer's message naming the file and line.
  ApiResponse Upload(std::string_view bytes, std::string_view name);
  // POST /api/uploads/U/import {"labels": {...}} (--write only): stores the upload with its
  // prepared sequences, then reopens the session so that the next query sees it: {id, status
  // ("inserted" | "skipped" | "updated"), note}.
  ApiResponse ImportUpload(std::string_view upload, std::string_view body);
  // POST /api/query {query: {id} | {upload}, frames "A:B", measure, k, where, partial, slide,
  // candidates, exact}: the JSON of `mocapdb query --json --path`.
  ApiResponse Query(std::string_view body);
  // POST /api/compare {query: ref, match: {id}, measure, partial, slide, frames, max_cells}:
  // {measure, score, raw_score, start_frame, end_frame, path, matrix {kind, rows, cols,
  // row_frames, col_frames, query_frames, match_frames, min, max, values}}.
  ApiResponse Compare(std::string_view body);

 private:
  struct UploadEntry {
    std::string id;  // "u1", "u2", ...
    mocapdb::Motion motion;
    std::string content_hash;  // of the uploaded bytes, as `import` hashes a file
  };
  WebApi(std::string path, WebApiOptions options, std::unique_ptr<SessionPool> pool);
  ApiResponse QueryNow(std::string_view body);
  ApiResponse CompareNow(std::string_view body);
  // A copy of upload `id` (so that no lock is held while it is searched); null when unknown.
  std::shared_ptr<const UploadEntry> FindUpload(std::string_view id) const;

  std::string path_;
  WebApiOptions options_;
  std::unique_ptr<SessionPool> pool_;
  std::unique_ptr<QueryWorkers> workers_;                  // runs QueryNow and CompareNow
  mutable std::mutex uploads_mu_;                          // guards uploads_ and next_upload_
  std::list<std::shared_ptr<const UploadEntry>> uploads_;  // newest last
  int64_t next_upload_ = 1;
};

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_WEB_API_H_
