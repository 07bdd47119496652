// The PostgreSQL extension (`CREATE EXTENSION mocapdb`: mocapdb--0.1.0.sql, then its update
// to 0.2.0): similar() and similarity() run the search pipeline of `mocapdb query` inside the
// server, over the archive of the calling database read in the calling transaction
// (spi_reader.h).
//
// Frames: each SQL function is a thin C frame that reads its arguments (PostgreSQL calls, no
// C++ objects alive), calls one C++ function that owns every C++ object and catches every
// exception (Compute*), and then, with those objects gone, raises the error PostgreSQL or the
// engine reported, or emits the rows from a plain result it frees itself on every path. So no
// PostgreSQL error jump crosses a C++ frame with objects to destroy, and no exception crosses
// PostgreSQL's frames. Cancel and statement_timeout reach the rerank through the query's
// cancel hook (QueryCancelPending, ProcDiePending) and SPI's own checks; they end the call with
// PostgreSQL's own "canceling statement" error. Worker threads never call PostgreSQL: _PG_init
// starts oneTBB's workers with every signal blocked, so that signals reach the backend's main
// thread only.
#include <pthread.h>

#include <csignal>
#include <exception>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "engine/parallel.h"
#include "engine/prepared_codec.h"
#include "engine/scorer.h"
#include "search/search_session.h"
#include "sql/postgres/spi_reader.h"
#include "storage/archive.h"

// clang-format off
extern "C" {
#include <postgres.h>
#include <fmgr.h>
#include <funcapi.h>
#include <miscadmin.h>
#include <catalog/pg_type.h>
#include <executor/spi.h>
#include <utils/builtins.h>
#include <utils/tuplestore.h>
}
// clang-format on

// The library is built with hidden visibility (only what the server looks up is exported; the
// engine's symbols never meet the server's), and PostgreSQL 15's PGDLLEXPORT is empty on Linux:
// the magic block and the SQL-callable functions are exported explicitly.
#pragma GCC visibility push(default)
extern "C" {
PG_MODULE_MAGIC;
void _PG_init(void);
PG_FUNCTION_INFO_V1(mocapdb_similar);
PG_FUNCTION_INFO_V1(mocapdb_similar_prepared);
PG_FUNCTION_INFO_V1(mocapdb_similarity);
}
#pragma GCC visibility pop

namespace {

using mocapdb::Result;
using mocapdb::Status;
using mocapdb::StatusCode;
namespace search = mocapdb::search;

// One row of similar(), as plain values.
struct Hit {
  int64_t motion_id = 0;
  std::string name;
  double score = 0;
  double raw_score = 0;
  int start_frame = -1;  // -1: NULL (whole-motion queries)
  int end_frame = -1;
  std::string path;  // "" : NULL
};

// What a C++ computation hands back to its C frame: hits and counts, or an error.
struct Outcome {
  bool ok = false;
  StatusCode code = StatusCode::kOk;
  std::string message;
  std::vector<Hit> hits;
  int passed_filter = 0, scored = 0, skipped_short = 0, other_layouts = 0;
  std::string coarse_filter;  // "" : NULL
  double score = 0;           // similarity()
};

// The arguments of similar(), read by the C frame.
struct SimilarArgs {
  const char* query = nullptr;  // a motion id or name
  // similar(bytea, ...): the query's engine::EncodePrepared bytes (then `query` is unused), the
  // configuration key they were prepared with, and the motion left out (0 = none).
  const char* prepared = nullptr;
  size_t prepared_size = 0;
  const char* configuration = nullptr;
  int64_t exclude_id = 0;
  const char* measure = "altk";
  int k = 10;
  const char* mode = "whole";
  int slide = 0;  // 0: NULL (the default)
  const char* filter = nullptr;
  int candidates = 0;
  bool exact = false;
  bool with_path = false;
};

void Fail(Outcome* out, const Status& status) {
  out->ok = false;
  out->code = status.code();
  out->message = std::string(status.message());
}

std::string PathJson(const std::vector<std::pair<int, int>>& path, int first_frame) {
  std::string out = "[";
  for (size_t i = 0; i < path.size(); ++i) {
    if (i) out += ',';
    out += '[' + std::to_string(path[i].first + first_frame) + ',' +
           std::to_string(path[i].second) + ']';
  }
  return out + ']';
}

// A search session over the calling database's archive (read-only).
Result<search::SearchSession> OpenSession() {
  auto reader = std::make_unique<mocapdb::sql::postgres::SpiReader>();
  MOCAPDB_ASSIGN_OR_RETURN(
      const mocapdb::sql::postgres::SpiRows schema,
      reader->Query("SELECT to_regclass('mocapdb.meta') IS NOT NULL", {}, "mocapdb"));
  if (schema.rows() != 1 || schema.at(0, 0).integer == 0) {
    return Status::NotFound("this database holds no mocapdb archive (no schema mocapdb)",
                            "import into it first: mocapdb import postgresql://.../dbname FILES");
  }
  mocapdb::Archive archive = mocapdb::Archive::FromBackend("mocapdb", std::move(reader));
  search::SessionOptions options;
  options.writable = false;
  return search::SearchSession::Open(std::move(archive), options);
}

Result<std::optional<mocapdb::engine::PartialMode>> ParseMode(const std::string& mode) {
  if (mode == "whole") return std::optional<mocapdb::engine::PartialMode>();
  if (mode == "subsequence") return std::optional(mocapdb::engine::PartialMode::kSubsequence);
  if (mode == "window") return std::optional(mocapdb::engine::PartialMode::kSlidingWindow);
  return Status::InvalidArgument(
      "similar(): mode", "unknown mode '" + mode + "'; choose whole, subsequence or window");
}

Result<mocapdb::engine::Measure> ParseMeasure(const char* function, const std::string& name) {
  Result<mocapdb::engine::Measure> measure = mocapdb::engine::ParseMeasure(name);
  if (!measure.ok()) {
    return Status::InvalidArgument(std::string(function) + "(): measure",
                                   "unknown measure '" + name + "'; choose altk, dtw or amss");
  }
  return measure;
}

Status RunSimilar(const SimilarArgs& args, Outcome* out) {
  search::QueryOptions options;
  MOCAPDB_ASSIGN_OR_RETURN(options.measure, ParseMeasure("similar", args.measure));
  if (args.k < 1 || args.k > 1'000'000) {
    return Status::InvalidArgument("similar(): k",
                                   "must be between 1 and 1000000, got " + std::to_string(args.k));
  }
  options.k = args.k;
  MOCAPDB_ASSIGN_OR_RETURN(auto mode, ParseMode(args.mode));
  options.partial = mode.has_value();
  if (mode) options.partial_options.mode = *mode;
  if (args.slide != 0) {
    if (args.slide < 1 || args.slide > 1'000'000) {
      return Status::InvalidArgument(
          "similar(): slide", "must be between 1 and 1000000, got " + std::to_string(args.slide));
    }
    options.partial_options.slide = args.slide;
  }
  if (args.filter != nullptr) options.where = args.filter;
  if (args.candidates < 0) {
    return Status::InvalidArgument("similar(): candidates", "must be >= 0 (0 = the default), got " +
                                                                std::to_string(args.candidates));
  }
  options.candidates = args.candidates;
  options.exact = args.exact;
  options.want_path = args.with_path;
  // Read on the calling thread between rerank batches: set by PostgreSQL's signal handlers
  // for a cancel or a statement_timeout.
  // Only the flags of a cancel or a termination: InterruptPending alone is also set for benign
  // work (sinval catch-up, notifications) that CHECK_FOR_INTERRUPTS does and returns from.
  options.cancelled = [] { return QueryCancelPending != 0 || ProcDiePending != 0; };
  MOCAPDB_ASSIGN_OR_RETURN(search::SearchSession session, OpenSession());
  search::SearchResult result;
  if (args.prepared != nullptr) {
    // The query prepared by the caller: only meaningful for the configuration it was prepared
    // with, which must be this archive's current one (the shards of one archive share it).
    const std::string& current = session.stored_configuration().key;
    if (args.configuration == nullptr || current != args.configuration) {
      return Status::InvalidArgument(
          "similar(): configuration",
          "the query was prepared with configuration '" +
              std::string(args.configuration == nullptr ? "" : args.configuration) +
              "', this archive's current configuration is '" + current +
              "' (every shard of an archive must have the same configuration)");
    }
    Result<mocapdb::engine::Prepared> query =
        mocapdb::engine::DecodePrepared(std::string_view(args.prepared, args.prepared_size));
    if (!query.ok()) return query.status().WithContext("similar(): query");
    MOCAPDB_ASSIGN_OR_RETURN(result, session.QueryPrepared(*query, options, args.exclude_id));
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(mocapdb::MotionInfo stored, session.archive().Resolve(args.query));
    MOCAPDB_ASSIGN_OR_RETURN(result, session.QueryStored(stored.id, -1, -1, options));
  }
  for (const search::SearchHit& hit : result.hits) {
    Hit row;
    row.motion_id = hit.motion_id;
    row.name = hit.name;
    row.score = hit.score.score;
    row.raw_score = hit.score.raw_score;
    if (options.partial) {
      row.start_frame = hit.score.start_frame;
      row.end_frame = hit.score.end_frame;
    }
    if (options.want_path) row.path = PathJson(hit.score.path, 0);
    out->hits.push_back(std::move(row));
  }
  out->passed_filter = result.passed_filter;
  out->scored = result.candidates;
  out->skipped_short = result.skipped_short;
  out->other_layouts = result.other_layouts;
  if (result.coarse_used()) out->coarse_filter = result.coarse_filter;
  return Status::Ok();
}

// Everything C++ of similar(): returns a new Outcome (the caller frees it with delete), never
// throws.
Outcome* ComputeSimilar(const SimilarArgs& args) noexcept {
  Outcome* out = new (std::nothrow) Outcome;
  if (out == nullptr) return nullptr;
  try {
    const Status status = RunSimilar(args, out);
    if (status.ok()) {
      out->ok = true;
    } else {
      Fail(out, status);
    }
  } catch (const std::exception& e) {
    out->hits.clear();
    Fail(out, Status::Internal("similar()", e.what()));
  } catch (...) {
    out->hits.clear();
    Fail(out, Status::Internal("similar()", "unexpected exception"));
  }
  return out;
}

Outcome* ComputeSimilarity(int64_t a, int64_t b, const char* measure_name, const char* mode_name,
                           int slide) noexcept {
  Outcome* out = new (std::nothrow) Outcome;
  if (out == nullptr) return nullptr;
  try {
    const auto run = [&]() -> Status {
      MOCAPDB_ASSIGN_OR_RETURN(mocapdb::engine::Measure measure,
                               ParseMeasure("similarity", measure_name));
      MOCAPDB_ASSIGN_OR_RETURN(auto mode, ParseMode(mode_name));
      std::optional<mocapdb::engine::PartialOptions> partial;
      if (mode) {
        partial.emplace();
        partial->mode = *mode;
        if (slide != 0) partial->slide = slide;
      }
      MOCAPDB_ASSIGN_OR_RETURN(search::SearchSession session, OpenSession());
      MOCAPDB_ASSIGN_OR_RETURN(mocapdb::engine::MatchScore score,
                               session.CompareStored(a, b, measure, partial ? &*partial : nullptr));
      out->score = score.score;
      return Status::Ok();
    };
    const Status status = run();
    if (status.ok()) {
      out->ok = true;
    } else {
      Fail(out, status);
    }
  } catch (const std::exception& e) {
    Fail(out, Status::Internal("similarity()", e.what()));
  } catch (...) {
    Fail(out, Status::Internal("similarity()", "unexpected exception"));
  }
  return out;
}

void Delete(Outcome* out) noexcept { delete out; }

// Raises what a computation reported: a caught PostgreSQL error as it was, a cancel as
// PostgreSQL's own, an engine error with its message. Frees `out` first. Returns only on
// success (then `out` is still owned by the caller).
void RaiseIfFailed(Outcome* out) {
  if (out == nullptr) ereport(ERROR, (errcode(ERRCODE_OUT_OF_MEMORY), errmsg("out of memory")));
  if (out->ok) return;
  // The message is copied into PostgreSQL memory before the C++ object goes.
  const char* message = pstrdup(out->message.c_str());
  const StatusCode code = out->code;
  Delete(out);
  mocapdb::sql::postgres::RethrowIfFailed();
  if (code == StatusCode::kCancelled) CHECK_FOR_INTERRUPTS();
  int sqlstate = ERRCODE_INTERNAL_ERROR;
  switch (code) {
    case StatusCode::kInvalidArgument:
      sqlstate = ERRCODE_INVALID_PARAMETER_VALUE;
      break;
    case StatusCode::kNotFound:
      sqlstate = ERRCODE_NO_DATA_FOUND;
      break;
    case StatusCode::kNotSupported:
      sqlstate = ERRCODE_FEATURE_NOT_SUPPORTED;
      break;
    case StatusCode::kCorruption:
      sqlstate = ERRCODE_DATA_CORRUPTED;
      break;
    case StatusCode::kCancelled:
      sqlstate = ERRCODE_QUERY_CANCELED;
      break;
    default:
      break;
  }
  ereport(ERROR, (errcode(sqlstate), errmsg("mocapdb: %s", message)));
}

void Connect() {
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "mocapdb: SPI_connect failed");
  mocapdb::sql::postgres::ClearFailure();
}

// Puts the rows of `out` into the result's tuplestore. PostgreSQL calls only, on plain values;
// a PostgreSQL error here frees `out` on its way up.
void EmitRows(FunctionCallInfo fcinfo, Outcome* out) {
  ReturnSetInfo* rsinfo = reinterpret_cast<ReturnSetInfo*>(fcinfo->resultinfo);
  PG_TRY();
  {
    for (size_t i = 0; i < out->hits.size(); ++i) {
      const Hit& hit = out->hits[i];
      Datum values[13];
      bool nulls[13] = {};
      values[0] = Int32GetDatum(static_cast<int32>(i + 1));
      values[1] = Int64GetDatum(hit.motion_id);
      values[2] = CStringGetTextDatum(hit.name.c_str());
      values[3] = Float8GetDatum(hit.score);
      values[4] = Float8GetDatum(hit.raw_score);
      nulls[5] = hit.start_frame < 0;
      values[5] = Int32GetDatum(hit.start_frame);
      nulls[6] = hit.end_frame < 0;
      values[6] = Int32GetDatum(hit.end_frame);
      nulls[7] = hit.path.empty();
      values[7] = nulls[7] ? Datum(0) : CStringGetTextDatum(hit.path.c_str());
      values[8] = Int32GetDatum(out->passed_filter);
      values[9] = Int32GetDatum(out->scored);
      values[10] = Int32GetDatum(out->skipped_short);
      values[11] = Int32GetDatum(out->other_layouts);
      nulls[12] = out->coarse_filter.empty();
      values[12] = nulls[12] ? Datum(0) : CStringGetTextDatum(out->coarse_filter.c_str());
      tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
    }
  }
  PG_CATCH();
  {
    Delete(out);
    PG_RE_THROW();
  }
  PG_END_TRY();
}

const char* TextArgOr(FunctionCallInfo fcinfo, int n, const char* fallback) {
  return PG_ARGISNULL(n) ? fallback : text_to_cstring(PG_GETARG_TEXT_PP(n));
}

// The arguments both similar() overloads share, from argument `first` on (measure, k, mode,
// slide, filter, candidates, exact, with_path), then the search and its rows.
Datum SimilarRows(FunctionCallInfo fcinfo, int first, SimilarArgs* args) {
  args->measure = TextArgOr(fcinfo, first, "altk");
  args->k = PG_ARGISNULL(first + 1) ? 10 : PG_GETARG_INT32(first + 1);
  args->mode = TextArgOr(fcinfo, first + 2, "whole");
  args->slide = PG_ARGISNULL(first + 3) ? 0 : PG_GETARG_INT32(first + 3);
  args->filter = TextArgOr(fcinfo, first + 4, nullptr);
  args->candidates = PG_ARGISNULL(first + 5) ? 0 : PG_GETARG_INT32(first + 5);
  args->exact = PG_ARGISNULL(first + 6) ? false : PG_GETARG_BOOL(first + 6);
  args->with_path = PG_ARGISNULL(first + 7) ? false : PG_GETARG_BOOL(first + 7);
  InitMaterializedSRF(fcinfo, 0);
  Connect();
  Outcome* out = ComputeSimilar(*args);
  RaiseIfFailed(out);
  EmitRows(fcinfo, out);
  Delete(out);
  SPI_finish();
  return (Datum)0;
}

}  // namespace

// oneTBB starts its workers on first use; start them here with every signal blocked, so that
// they inherit the blocked mask and PostgreSQL's signals always reach the main thread.
void _PG_init(void) {
  sigset_t all, old;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, &old);
  try {
    mocapdb::engine::ParallelFor(256, 0, [](size_t) {});
  } catch (...) {
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
}

// similar(query text, measure, k, mode, slide, filter, candidates, exact, with_path)
Datum mocapdb_similar(PG_FUNCTION_ARGS) {
  if (PG_ARGISNULL(0)) {
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED),
                    errmsg("similar(): the query (a motion id or name) is required")));
  }
  SimilarArgs args;
  // similar(bigint, ...) and similar(text, ...) share this entry point.
  if (get_fn_expr_argtype(fcinfo->flinfo, 0) == INT8OID) {
    args.query = psprintf(INT64_FORMAT, PG_GETARG_INT64(0));
  } else {
    args.query = text_to_cstring(PG_GETARG_TEXT_PP(0));
  }
  return SimilarRows(fcinfo, 1, &args);
}

// similar(query bytea, configuration text, exclude_id bigint, measure, k, mode, slide, filter,
// candidates, exact, with_path)
Datum mocapdb_similar_prepared(PG_FUNCTION_ARGS) {
  if (PG_ARGISNULL(0) || PG_ARGISNULL(1)) {
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED),
                    errmsg("similar(): the prepared query (bytea) and its configuration (text) "
                           "are required")));
  }
  SimilarArgs args;
  bytea* prepared = PG_GETARG_BYTEA_PP(0);
  args.prepared = VARDATA_ANY(prepared);
  args.prepared_size = VARSIZE_ANY_EXHDR(prepared);
  args.configuration = text_to_cstring(PG_GETARG_TEXT_PP(1));
  args.exclude_id = PG_ARGISNULL(2) ? 0 : PG_GETARG_INT64(2);
  return SimilarRows(fcinfo, 3, &args);
}

// similarity(a bigint, b bigint, measure, mode, slide)
Datum mocapdb_similarity(PG_FUNCTION_ARGS) {
  if (PG_ARGISNULL(0) || PG_ARGISNULL(1)) PG_RETURN_NULL();
  const int64 a = PG_GETARG_INT64(0);
  const int64 b = PG_GETARG_INT64(1);
  const char* measure = TextArgOr(fcinfo, 2, "altk");
  const char* mode = TextArgOr(fcinfo, 3, "whole");
  const int slide = PG_ARGISNULL(4) ? 0 : PG_GETARG_INT32(4);
  Connect();
  Outcome* out = ComputeSimilarity(a, b, measure, mode, slide);
  RaiseIfFailed(out);
  const double score = out->score;
  Delete(out);
  SPI_finish();
  PG_RETURN_FLOAT8(score);
}
