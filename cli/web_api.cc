// The browser view's JSON API: see web_api.h.
#include "cli/web_api.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <utility>

#include "cli/frame_range.h"
#include "cli/motion_json.h"
#include "cli/pair_comparison.h"
#include "cli/pictures.h"
#include "cli/query_json.h"
#include "cli/query_workers.h"
#include "cli/web_labels_api.h"
#include "engine/local_matrix.h"
#include "engine/partial.h"
#include "engine/scorer.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/import_batch.h"
#include "storage/archive.h"
#include "storage/content_hash.h"

namespace mocapdb::cli {
namespace {

using nlohmann::json;

ApiResponse Error(int status, std::string message) {
  return {status, json{{"error", std::move(message)}}};
}

ApiResponse Ok(json body) { return {200, std::move(body)}; }

// Typed reads of a request object's optional fields (house rule 9: no exceptions, so every
// field is checked before it is read). Each returns false and sets *error naming the field.
class Fields {
 public:
  explicit Fields(const json& object) : object_(object) {}

  bool Int(const char* key, int64_t* out, std::string* error) const {
    const json* v = Find(key);
    if (v == nullptr) return true;
    if (!v->is_number_integer()) return Fail(key, "an integer", error);
    *out = v->get<int64_t>();
    return true;
  }
  bool Bool(const char* key, bool* out, std::string* error) const {
    const json* v = Find(key);
    if (v == nullptr) return true;
    if (!v->is_boolean()) return Fail(key, "true or false", error);
    *out = v->get<bool>();
    return true;
  }
  bool String(const char* key, std::string* out, std::string* error) const {
    const json* v = Find(key);
    if (v == nullptr) return true;
    if (!v->is_string()) return Fail(key, "a string", error);
    *out = v->get<std::string>();
    return true;
  }
  const json* Find(const char* key) const {
    auto it = object_.find(key);
    return it == object_.end() || it->is_null() ? nullptr : &*it;
  }

 private:
  static bool Fail(const char* key, const char* what, std::string* error) {
    *error = std::string("\"") + key + "\" must be " + what;
    return false;
  }
  const json& object_;
};

// A request body as a JSON object, or an error response.
Result<json> ParseBody(std::string_view body) {
  json parsed = json::parse(body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) return Status::InvalidArgument("request", "the body is not JSON");
  if (!parsed.is_object()) return Status::InvalidArgument("request", "the body is not an object");
  return parsed;
}

// A stage root (pictures.h: IsStageRoot) is sent as a gap with its children as roots, so the
// page neither draws a bone to the stage origin nor frames its camera around it.
json PosesJson(const Motion& motion) {
  const bool stage_root = IsStageRoot(motion);
  json joints = json::array();
  for (const Joint& joint : motion.skeleton.joints) {
    joints.push_back(
        {{"name", joint.name}, {"parent", stage_root && joint.parent == 0 ? -1 : joint.parent}});
  }
  // Millimetre-or-finer precision in any unit (cm, m, mm) keeps the JSON about half the size of
  // full float precision.
  json positions = json::array();
  const PoseMatrix& p = motion.positions;
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    for (Eigen::Index c = 0; c < p.cols(); ++c) {
      const float v = p(f, c);
      if (std::isfinite(v) && !(stage_root && c < 3)) {
        positions.push_back(std::round(static_cast<double>(v) * 1e4) / 1e4);
      } else {
        positions.push_back(nullptr);
      }
    }
  }
  return {{"name", motion.name},
          {"fps", motion.frame_rate_hz},
          {"frames", motion.frame_count},
          {"up", std::string(1, static_cast<char>('x' + DisplayUpAxis(motion)))},
          {"stage_root", stage_root},
          {"joints", std::move(joints)},
          {"positions", std::move(positions)}};
}

// Frames `frames` ("A:B"; empty: all) of `clip`, and where they start in it.
Result<Motion> CutFrames(const Motion& clip, const std::string& frames, int* first_frame) {
  *first_frame = 0;
  if (frames.empty()) return clip;
  MOCAPDB_ASSIGN_OR_RETURN(auto range, ParseFrameRange(frames, clip.frame_count));
  *first_frame = range.first;
  return SliceFrames(clip, range.first, range.second);
}

int HttpStatusFor(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return 200;
    case StatusCode::kInvalidArgument:
      return 400;
    case StatusCode::kNotFound:
      return 404;
    case StatusCode::kNotSupported:
      return 409;
    case StatusCode::kBusy:
      return 503;
    case StatusCode::kCancelled:
      return 499;  // the client closed the request (nginx's code)
    case StatusCode::kCorruption:
    case StatusCode::kIOError:
    case StatusCode::kInternal:
      return 500;
  }
  return 500;
}

ApiResponse TooManyFrames(int frames, const WebApiOptions& options) {
  return Error(400, "query: " + std::to_string(frames) + " frames; this server takes queries of " +
                        "at most " + std::to_string(options.max_query_frames) +
                        " frames (--max-query-frames): pick a range with \"frames\"");
}

}  // namespace

ApiResponse ErrorResponse(const Status& status) {
  return Error(HttpStatusFor(status.code()), std::string(status.message()));
}

namespace {

// A query's error; its cancellation is the time limit's (the only canceller here): 503.
ApiResponse TimedErrorResponse(const Status& status, const WebApiOptions& options) {
  if (!status.IsCancelled()) return ErrorResponse(status);
  char seconds[32];
  std::snprintf(seconds, sizeof seconds, "%g", options.max_request_seconds);
  return Error(503, std::string("query: cancelled after this server's limit of ") + seconds +
                        " s per request (--max-query-seconds); narrow it with \"where\", a " +
                        "smaller \"frames\" range or fewer \"candidates\"");
}

}  // namespace

// A session of `lane` for this call, or the error response of waiting for one.
#define MOCAPDB_API_LEASE(lease, lane)                                      \
  Result<SessionPool::Lease> lease##_or = pool_->Acquire(lane, Deadline()); \
  if (!lease##_or.ok()) return ErrorResponse(lease##_or.status());          \
  SessionPool::Lease& lease = *lease##_or

WebApi::WebApi(std::string path, WebApiOptions options, std::unique_ptr<SessionPool> pool)
    : path_(std::move(path)),
      options_(options),
      pool_(std::move(pool)),
      workers_(std::make_unique<QueryWorkers>(pool_->sessions(SessionPool::Lane::kQuery),
                                              options.query_nice)) {}

WebApi::~WebApi() = default;

ApiResponse WebApi::Query(std::string_view body) {
  return workers_->Run([this, body] { return QueryNow(body); });
}

ApiResponse WebApi::Compare(std::string_view body) {
  return workers_->Run([this, body] { return CompareNow(body); });
}

Result<std::unique_ptr<WebApi>> WebApi::Open(const std::string& path,
                                             const WebApiOptions& options) {
  SessionPoolOptions pool_options = options.sessions;
  pool_options.writable = options.writable;
  MOCAPDB_ASSIGN_OR_RETURN(std::unique_ptr<SessionPool> pool,
                           SessionPool::Open(path, pool_options));
  return std::unique_ptr<WebApi>(new WebApi(path, options, std::move(pool)));
}

SessionPool::Clock::time_point WebApi::Deadline() const {
  return SessionPool::Clock::now() +
         std::chrono::duration_cast<SessionPool::Clock::duration>(
             std::chrono::duration<double>(options_.max_request_seconds));
}

std::shared_ptr<const WebApi::UploadEntry> WebApi::FindUpload(std::string_view id) const {
  std::lock_guard<std::mutex> lock(uploads_mu_);
  for (const auto& entry : uploads_) {
    if (entry->id == id) return entry;
  }
  return nullptr;
}

ApiResponse WebApi::Archive() {
  MOCAPDB_API_LEASE(lease, SessionPool::Lane::kBrowse);
  search::SearchSession& session = lease.session();
  Result<int64_t> count = session.archive().MotionCount();
  if (!count.ok()) return ErrorResponse(count.status());
  Result<std::map<std::string, std::vector<std::string>>> values = session.archive().LabelValues();
  if (!values.ok()) return ErrorResponse(values.status());
  json labels = json::object();
  for (const auto& [key, list] : *values) labels[key] = list;
  return Ok(
      {{"path", ArchiveDisplayName(path_)},  // a server's URI without its password
       {"motions", *count},
       {"read_only", !options_.writable},
       {"ready", session.missing() == 0},
       {"configuration",
        {{"id", session.stored_configuration().id}, {"key", session.stored_configuration().key}}},
       {"labels", std::move(labels)}});
}

ApiResponse WebApi::Motions(std::string_view where, int64_t limit, int64_t offset) {
  if (offset < 0) return Error(400, "offset must be >= 0");
  MOCAPDB_API_LEASE(lease, SessionPool::Lane::kBrowse);
  search::SearchSession& session = lease.session();
  Result<std::vector<MotionInfo>> motions = session.archive().List(where);
  if (!motions.ok()) return ErrorResponse(motions.status());
  json list = json::array();
  const int64_t count = static_cast<int64_t>(motions->size());
  const int64_t end = limit > 0 ? std::min(count, offset + limit) : count;
  for (int64_t i = offset; i < end; ++i) list.push_back(MotionInfoJson((*motions)[i]));
  return Ok({{"count", count}, {"motions", std::move(list)}});
}

ApiResponse WebApi::Motion(int64_t id) {
  MOCAPDB_API_LEASE(lease, SessionPool::Lane::kBrowse);
  search::SearchSession& session = lease.session();
  Result<MotionInfo> info = session.archive().Info(id);
  if (!info.ok()) return ErrorResponse(info.status());
  return Ok(MotionInfoJson(*info));
}

ApiResponse WebApi::StoredPoses(int64_t id) {
  MOCAPDB_API_LEASE(lease, SessionPool::Lane::kBrowse);
  search::SearchSession& session = lease.session();
  Result<mocapdb::Motion> motion = session.archive().Load(id);
  if (!motion.ok()) return ErrorResponse(motion.status());
  return Ok(PosesJson(*motion));
}

ApiResponse WebApi::UploadPoses(std::string_view upload) {
  const std::shared_ptr<const UploadEntry> entry = FindUpload(upload);
  if (entry == nullptr) return Error(404, "upload " + std::string(upload) + ": no such upload");
  return Ok(PosesJson(entry->motion));
}

ApiResponse WebApi::Upload(std::string_view bytes, std::string_view name) {
  if (bytes.size() > options_.max_upload_bytes) {
    return Error(413, "upload of " + std::to_string(bytes.size()) + " bytes: larger than the " +
                          std::to_string(options_.max_upload_bytes) + "-byte limit");
  }
  // Only the file name counts: an upload never names a place on the server's disk.
  std::string file = std::filesystem::path(std::string(name)).filename().string();
  if (file.empty() || file == "." || file == "..") file = "upload.bvh";
  const MotionFormat format = DetectFormat(bytes, file);
  if (format != MotionFormat::kBvh && format != MotionFormat::kC3d &&
      format != MotionFormat::kTrc && format != MotionFormat::kFbx &&
      format != MotionFormat::kGltf && format != MotionFormat::kCollada) {
    return Error(400, file + ": uploads take one BVH, C3D, TRC, FBX, glTF or Collada file (" +
                          std::string(MotionFormatName(format)) + " is not a single-file motion)");
  }
  // A scene is parsed in the helper process (isolated_parse.h) and may not name files on the
  // server's disk (a .gltf's buffers must be embedded, or the file a .glb).
  ParseOptions parse;
  parse.scene_external_files = false;
  Result<mocapdb::Motion> motion = ParseMotion(bytes, file, parse);
  if (!motion.ok()) return ErrorResponse(motion.status());
  auto entry = std::make_shared<UploadEntry>();
  entry->motion = std::move(motion).value();
  entry->content_hash = ContentHash(bytes);
  std::lock_guard<std::mutex> lock(uploads_mu_);
  entry->id = "u" + std::to_string(next_upload_++);
  json out = {{"upload", entry->id},
              {"name", entry->motion.name},
              {"format", entry->motion.format},
              {"frames", entry->motion.frame_count},
              {"fps", entry->motion.frame_rate_hz},
              {"joints", entry->motion.joint_count()}};
  uploads_.push_back(std::move(entry));
  while (static_cast<int>(uploads_.size()) > options_.max_uploads) uploads_.pop_front();
  return Ok(std::move(out));
}

ApiResponse WebApi::ImportUpload(std::string_view upload, std::string_view body) {
  if (!options_.writable) {
    return Error(403, ArchiveDisplayName(path_) +
                          ": the archive is served read-only; start `mocapdb serve` with "
                          "--write to import uploads");
  }
  const std::shared_ptr<const UploadEntry> entry = FindUpload(upload);
  if (entry == nullptr) return Error(404, "upload " + std::string(upload) + ": no such upload");
  Result<json> request = body.empty() ? Result<json>(json::object()) : ParseBody(body);
  if (!request.ok()) return ErrorResponse(request.status());
  mocapdb::Motion motion = entry->motion;
  MOCAPDB_API_LEASE(lease, SessionPool::Lane::kWrite);
  search::SearchSession& session = lease.session();
  if (const json* labels = Fields(*request).Find("labels")) {
    if (!labels->is_object()) return Error(400, "\"labels\" must be an object of strings");
    for (const auto& [key, value] : labels->items()) {
      if (!value.is_string() || key.empty()) {
        return Error(400, "\"labels\" must be an object of strings");
      }
      motion.labels[key] = value.get<std::string>();
    }
  }
  Result<search::PreparedForStorage> prepared =
      search::PrepareForStorage(motion, session.search_config(), session.stored_configuration().id);
  if (!prepared.ok()) return ErrorResponse(prepared.status());
  Result<PutResult> put = session.archive().Put(motion, entry->content_hash, prepared->row);
  if (!put.ok()) return ErrorResponse(put.status());
  const char* kind = put->kind == PutKind::kInserted  ? "inserted"
                     : put->kind == PutKind::kSkipped ? "skipped"
                                                      : "updated";
  Status reopened = lease.Written();
  if (!reopened.ok()) return ErrorResponse(reopened);
  json out = {{"id", put->id}, {"status", kind}, {"note", put->note}};
  const std::string left_out = search::LeftOutWarning(prepared->prepared, motion.joint_count());
  if (!left_out.empty()) out["warnings"] = json::array({entry->motion.name + ": " + left_out});
  return Ok(std::move(out));
}

ApiResponse WebApi::QueryNow(std::string_view body) {
  const SessionPool::Clock::time_point deadline = Deadline();
  Result<json> request = ParseBody(body);
  if (!request.ok()) return ErrorResponse(request.status());
  const Fields fields(*request);
  std::string error, measure_name = "altk", frames;
  int64_t k = 10, slide = 0, candidates = 0;
  search::QueryOptions q;
  if (!fields.String("measure", &measure_name, &error) || !fields.Int("k", &k, &error) ||
      !fields.String("where", &q.where, &error) || !fields.Bool("partial", &q.partial, &error) ||
      !fields.Int("slide", &slide, &error) || !fields.Int("candidates", &candidates, &error) ||
      !fields.Bool("exact", &q.exact, &error) || !fields.String("frames", &frames, &error)) {
    return Error(400, error);
  }
  Result<engine::Measure> measure = engine::ParseMeasure(measure_name);
  if (!measure.ok()) return ErrorResponse(measure.status());
  if (k < 1 || k > options_.max_k) {
    return Error(400, "k must be between 1 and " + std::to_string(options_.max_k) + ", got " +
                          std::to_string(k));
  }
  if (slide < 0 || candidates < 0 || candidates > 1000000) {
    return Error(400, "slide and candidates must be >= 0 (candidates at most 1000000)");
  }
  q.measure = *measure;
  q.k = static_cast<int>(k);
  q.candidates = static_cast<int>(candidates);
  q.want_path = true;
  q.threads = options_.query_threads;
  if (slide > 0) {
    if (!q.partial) return Error(400, "\"slide\" needs \"partial\": true");
    q.partial_options.mode = engine::PartialMode::kSlidingWindow;
    q.partial_options.slide = static_cast<int>(slide);
  }
  const json* ref = fields.Find("query");
  if (ref == nullptr || !ref->is_object()) {
    return Error(400, "\"query\" must be {\"id\": N} or {\"upload\": \"u1\"}");
  }
  const Fields ref_fields(*ref);
  int64_t id = 0;
  std::string upload;
  if (!ref_fields.Int("id", &id, &error) || !ref_fields.String("upload", &upload, &error)) {
    return Error(400, "query: " + error);
  }
  q.cancelled = [deadline] { return SessionPool::Clock::now() > deadline; };
  Result<SessionPool::Lease> lease = pool_->Acquire(SessionPool::Lane::kQuery, deadline);
  if (!lease.ok()) return ErrorResponse(lease.status());
  search::SearchSession& session = lease->session();
  Result<search::SearchResult> result = Status::Internal("query");
  json query_json;
  int first_frame = 0;
  if (id != 0) {
    Result<MotionInfo> info = session.archive().Info(id);
    if (!info.ok()) return ErrorResponse(info.status());
    int first = -1, last = -1;
    if (!frames.empty()) {
      Result<std::pair<int, int>> range = ParseFrameRange(frames, info->frame_count);
      if (!range.ok()) return ErrorResponse(range.status());
      std::tie(first, last) = *range;
    }
    const int frame_count = first < 0 ? info->frame_count : last - first + 1;
    if (frame_count > options_.max_query_frames) return TooManyFrames(frame_count, options_);
    result = session.QueryStored(id, first, last, q);
    first_frame = std::max(first, 0);
    query_json = {{"motion_id", id},
                  {"name", info->name},
                  {"first_frame", first_frame},
                  {"frames", first < 0 ? info->frame_count : last - first + 1}};
  } else if (!upload.empty()) {
    const std::shared_ptr<const UploadEntry> entry = FindUpload(upload);
    if (entry == nullptr) return Error(404, "upload " + upload + ": no such upload");
    Result<mocapdb::Motion> cut = CutFrames(entry->motion, frames, &first_frame);
    if (!cut.ok()) return ErrorResponse(cut.status());
    const mocapdb::Motion& clip = *cut;
    if (clip.frame_count > options_.max_query_frames) {
      return TooManyFrames(clip.frame_count, options_);
    }
    query_json = {{"upload", upload},
                  {"name", clip.name},
                  {"first_frame", first_frame},
                  {"frames", clip.frame_count}};
    result = session.Query(clip, q);
  } else {
    return Error(400, "\"query\" must be {\"id\": N} or {\"upload\": \"u1\"}");
  }
  if (!result.ok()) return TimedErrorResponse(result.status(), options_);
  return Ok(QueryResultJson(session, q, *result, std::move(query_json), first_frame));
}

ApiResponse WebApi::CompareNow(std::string_view body) {
  const SessionPool::Clock::time_point deadline = Deadline();
  Result<json> request = ParseBody(body);
  if (!request.ok()) return ErrorResponse(request.status());
  const Fields fields(*request);
  std::string error, measure_name = "altk", frames;
  int64_t slide = 0, max_cells = 200;
  bool partial = false;
  if (!fields.String("measure", &measure_name, &error) ||
      !fields.Bool("partial", &partial, &error) || !fields.Int("slide", &slide, &error) ||
      !fields.String("frames", &frames, &error) || !fields.Int("max_cells", &max_cells, &error)) {
    return Error(400, error);
  }
  Result<engine::Measure> measure = engine::ParseMeasure(measure_name);
  if (!measure.ok()) return ErrorResponse(measure.status());
  if (max_cells < 1 || max_cells > options_.max_cells) {
    return Error(400, "max_cells must be between 1 and " + std::to_string(options_.max_cells));
  }
  if (slide < 0 || (slide > 0 && !partial)) {
    return Error(400, "\"slide\" must be >= 0 and needs \"partial\": true");
  }
  const json* ref = fields.Find("query");
  const json* match = fields.Find("match");
  if (ref == nullptr || !ref->is_object() || match == nullptr || !match->is_object()) {
    return Error(400,
                 "\"query\" ({\"id\": N} or {\"upload\": \"u1\"}) and \"match\" "
                 "({\"id\": N}) are required");
  }
  int64_t query_id = 0, match_id = 0;
  std::string upload;
  if (!Fields(*ref).Int("id", &query_id, &error) ||
      !Fields(*ref).String("upload", &upload, &error) ||
      !Fields(*match).Int("id", &match_id, &error)) {
    return Error(400, error);
  }
  if (match_id == 0) return Error(400, "\"match\" must be {\"id\": N}");
  Result<SessionPool::Lease> lease = pool_->Acquire(SessionPool::Lane::kQuery, deadline);
  if (!lease.ok()) return ErrorResponse(lease.status());
  search::SearchSession& session = lease->session();
  // The query's prepared sequences: stored ones for a whole stored motion (what a query
  // compares), else prepared now from the (cut) clip.
  std::shared_ptr<const engine::Prepared> query;
  int first_frame = 0;
  mocapdb::Motion clip;
  if (query_id != 0 && frames.empty()) {
    Result<std::shared_ptr<const engine::Prepared>> stored = session.StoredSequences(query_id);
    if (!stored.ok()) return ErrorResponse(stored.status());
    query = *stored;
  } else {
    if (query_id != 0) {
      Result<mocapdb::Motion> loaded = session.archive().Load(query_id);
      if (!loaded.ok()) return ErrorResponse(loaded.status());
      clip = std::move(loaded).value();
    } else if (!upload.empty()) {
      const std::shared_ptr<const UploadEntry> entry = FindUpload(upload);
      if (entry == nullptr) return Error(404, "upload " + upload + ": no such upload");
      clip = entry->motion;
    } else {
      return Error(400, "\"query\" must be {\"id\": N} or {\"upload\": \"u1\"}");
    }
    Result<mocapdb::Motion> cut = CutFrames(clip, frames, &first_frame);
    if (!cut.ok()) return ErrorResponse(cut.status());
    if (cut->frame_count > options_.max_query_frames) {
      return TooManyFrames(cut->frame_count, options_);
    }
    Result<engine::Prepared> prepared = session.PrepareClip(*cut);
    if (!prepared.ok()) return ErrorResponse(prepared.status());
    query = std::make_shared<const engine::Prepared>(std::move(prepared).value());
  }
  engine::PartialOptions partial_options;
  if (slide > 0) {
    partial_options.mode = engine::PartialMode::kSlidingWindow;
    partial_options.slide = static_cast<int>(slide);
  }
  Result<PairComparison> pair =
      ComparePair(session, *query, first_frame, match_id, *measure,
                  partial ? &partial_options : nullptr, static_cast<int>(max_cells));
  if (!pair.ok()) return ErrorResponse(pair.status());
  const engine::MatchScore& score = pair->score;
  const engine::LocalMatrix& matrix = pair->matrix;
  json path = json::array();
  for (const auto& [i, j] : score.path) path.push_back({i, j});
  return Ok({{"measure", std::string(engine::MeasureName(*measure))},
             {"score", score.score},
             {"raw_score", score.raw_score},
             {"start_frame", score.start_frame},
             {"end_frame", score.end_frame},
             {"path", std::move(path)},
             {"matrix",
              {{"kind", std::string(engine::LocalMatrixKindName(matrix.kind))},
               {"rows", matrix.rows},
               {"cols", matrix.cols},
               {"row_frames", matrix.row_frames},
               {"col_frames", matrix.col_frames},
               {"first_query_frame", first_frame},
               {"query_frames", pair->query_frames},
               {"match_frames", pair->match_frames},
               {"min", matrix.min},
               {"max", matrix.max},
               {"values", matrix.values}}}});
}

namespace {

int64_t ToInt(const std::string& text, int64_t fallback) {
  if (text.empty()) return fallback;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  return end != nullptr && *end == '\0' ? v : fallback;
}

}  // namespace

std::vector<ApiRoute> ApiRoutes() {
  using R = const ApiRequest&;
  std::vector<ApiRoute> routes = {
      {"GET", "/api/archive", Role::kRead, [](WebApi& api, R) { return api.Archive(); }},
      {"GET", "/api/motions", Role::kRead,
       [](WebApi& api, R r) {
         return api.Motions(r.param("where"), ToInt(r.param("limit"), 0),
                            ToInt(r.param("offset"), 0));
       }},
      {"GET", R"(/api/motions/(\d+))", Role::kRead,
       [](WebApi& api, R r) { return api.Motion(ToInt(r.captures.at(0), 0)); }},
      {"GET", R"(/api/motions/(\d+)/poses)", Role::kRead,
       [](WebApi& api, R r) { return api.StoredPoses(ToInt(r.captures.at(0), 0)); }},
      {"GET", R"(/api/uploads/(u\d+)/poses)", Role::kRead,
       [](WebApi& api, R r) { return api.UploadPoses(r.captures.at(0)); }},
      // An upload is searched, not stored: a read. Storing it is the write below.
      {"POST", "/api/uploads", Role::kRead,
       [](WebApi& api, R r) { return api.Upload(r.body, r.param("name")); }},
      {"POST", R"(/api/uploads/(u\d+)/import)", Role::kWrite,
       [](WebApi& api, R r) { return api.ImportUpload(r.captures.at(0), r.body); }},
      {"POST", "/api/query", Role::kRead, [](WebApi& api, R r) { return api.Query(r.body); }},
      {"POST", "/api/compare", Role::kRead, [](WebApi& api, R r) { return api.Compare(r.body); }},
  };
  // Endpoints defined in other files append theirs here.
  for (ApiRoute& route : SuggestedLabelRoutes()) routes.push_back(std::move(route));
  return routes;
}

}  // namespace mocapdb::cli
