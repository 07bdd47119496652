// The scalar SQL functions of sql/sqlite_functions.h, the per-connection context they share with
// the `similar` table (sql/similar_table.cc), and the argument readers.
#include "sql/sqlite_functions.h"

#include <sqlite3.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "engine/scorer.h"
#include "sql/internal/function_context.h"
#include "storage/archive.h"

namespace mocapdb::sql {
namespace internal {
namespace {

Result<int64_t> PragmaInteger(sqlite3* db, const char* sql) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK) {
    return Status::Internal(sql, sqlite3_errmsg(db));
  }
  int64_t value = -1;
  if (sqlite3_step(stmt) == SQLITE_ROW) value = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  return value;
}

std::string Argument(const char* function, int index, const char* what) {
  return std::string(function) + "(): argument " + std::to_string(index + 1) + " (" + what + ")";
}

}  // namespace

Result<search::SearchSession*> FunctionContext::Session() {
  MOCAPDB_ASSIGN_OR_RETURN(const int64_t version, PragmaInteger(db_, "PRAGMA main.data_version"));
  const int64_t changes = sqlite3_total_changes64(db_);
  if (session_ && version == data_version_ && changes == total_changes_) return session_.get();
  session_.reset();
  const char* file = sqlite3_db_filename(db_, "main");
  if (file == nullptr || file[0] == '\0') {
    return Status::NotSupported("mocapdb",
                                "the main database is not a file: the similarity functions "
                                "need an archive made by mocapdb");
  }
  OpenOptions open;
  open.read_only = true;
  MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(file, open));
  search::SessionOptions options;
  options.writable = false;
  MOCAPDB_ASSIGN_OR_RETURN(search::SearchSession session, search::SearchSession::Open(std::move(archive), options));
  session_ = std::make_unique<search::SearchSession>(std::move(session));
  data_version_ = version;
  total_changes_ = changes;
  return session_.get();
}

std::string DescribeValue(sqlite3_value* v) {
  switch (sqlite3_value_type(v)) {
    case SQLITE_NULL:
      return "NULL";
    case SQLITE_INTEGER:
      return std::to_string(sqlite3_value_int64(v));
    case SQLITE_FLOAT: {
      char buf[40];
      std::snprintf(buf, sizeof buf, "real %.15g", sqlite3_value_double(v));
      return buf;
    }
    case SQLITE_BLOB:
      return "a blob of " + std::to_string(sqlite3_value_bytes(v)) + " bytes";
    default: {
      std::string text(reinterpret_cast<const char*>(sqlite3_value_text(v)),
                       static_cast<size_t>(sqlite3_value_bytes(v)));
      if (text.size() > 60) text = text.substr(0, 57) + "...";
      return "text '" + text + "'";
    }
  }
}

Result<int64_t> IntegerArg(sqlite3_value* v, const char* function, int index, const char* what) {
  // Text that reads as an integer ('12') is accepted, as SQLite's own affinity would.
  if (sqlite3_value_numeric_type(v) != SQLITE_INTEGER) {
    return Status::InvalidArgument(Argument(function, index, what),
                                   "must be an integer, got " + DescribeValue(v));
  }
  return static_cast<int64_t>(sqlite3_value_int64(v));
}

Result<std::string> TextArg(sqlite3_value* v, const char* function, int index, const char* what) {
  if (sqlite3_value_type(v) != SQLITE_TEXT) {
    return Status::InvalidArgument(Argument(function, index, what),
                                   "must be text, got " + DescribeValue(v));
  }
  return std::string(reinterpret_cast<const char*>(sqlite3_value_text(v)),
                     static_cast<size_t>(sqlite3_value_bytes(v)));
}

Result<engine::Measure> MeasureArg(sqlite3_value* v, const char* function, int index) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string name, TextArg(v, function, index, "the measure"));
  Result<engine::Measure> measure = engine::ParseMeasure(name);
  if (!measure.ok()) {
    return Status::InvalidArgument(Argument(function, index, "the measure"),
                                   "unknown measure '" + name + "'; choose altk, dtw or amss");
  }
  return measure;
}

Result<std::optional<engine::PartialMode>> ModeArg(sqlite3_value* v, const char* function,
                                                   int index) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string mode, TextArg(v, function, index, "the mode"));
  if (mode == "whole") return std::optional<engine::PartialMode>();
  if (mode == "subsequence") return std::optional(engine::PartialMode::kSubsequence);
  if (mode == "window") return std::optional(engine::PartialMode::kSlidingWindow);
  return Status::InvalidArgument(
      Argument(function, index, "the mode"),
      "unknown mode '" + mode + "'; choose whole, subsequence or window");
}

}  // namespace internal

namespace {

using internal::FunctionContext;

void Fail(sqlite3_context* ctx, const Status& status) {
  const std::string message(status.message());
  sqlite3_result_error(ctx, message.c_str(), static_cast<int>(message.size()));
}

FunctionContext* ContextOf(sqlite3_context* ctx) {
  return static_cast<FunctionContext*>(sqlite3_user_data(ctx));
}

// similarity(a, b [, measure [, mode [, slide]]])
void SimilarityFunction(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  constexpr const char* kName = "similarity";
  Result<int64_t> a = internal::IntegerArg(argv[0], kName, 0, "a motion id");
  if (!a.ok()) return Fail(ctx, a.status());
  Result<int64_t> b = internal::IntegerArg(argv[1], kName, 1, "a motion id");
  if (!b.ok()) return Fail(ctx, b.status());
  engine::Measure measure = engine::Measure::kAltk;
  if (argc > 2) {
    Result<engine::Measure> m = internal::MeasureArg(argv[2], kName, 2);
    if (!m.ok()) return Fail(ctx, m.status());
    measure = *m;
  }
  std::optional<engine::PartialOptions> partial;
  if (argc > 3) {
    Result<std::optional<engine::PartialMode>> mode = internal::ModeArg(argv[3], kName, 3);
    if (!mode.ok()) return Fail(ctx, mode.status());
    if (mode->has_value()) {
      partial.emplace();
      partial->mode = **mode;
    }
  }
  if (argc > 4) {
    Result<int64_t> slide = internal::IntegerArg(argv[4], kName, 4, "the slide");
    if (!slide.ok()) return Fail(ctx, slide.status());
    if (*slide < 1 || *slide > 1'000'000) {
      return Fail(ctx, Status::InvalidArgument(
                           "similarity(): argument 5 (the slide)",
                           "must be between 1 and 1000000, got " + std::to_string(*slide)));
    }
    if (partial) partial->slide = static_cast<int>(*slide);
  }
  Result<search::SearchSession*> session = ContextOf(ctx)->Session();
  if (!session.ok()) return Fail(ctx, session.status().WithContext(kName));
  Result<engine::MatchScore> score =
      (*session)->CompareStored(*a, *b, measure, partial ? &*partial : nullptr);
  if (!score.ok()) return Fail(ctx, score.status().WithContext(kName));
  sqlite3_result_double(ctx, score->score);
}

// Runs `sql` (one ?1 motion id, optionally ?2 text) on the calling connection, calling `row`
// for each result row. SQLite's message on failure.
template <class Row>
Status QueryLabels(sqlite3* db, const char* sql, int64_t id, const std::string* key, Row row) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK) {
    return Status::Internal("labels", sqlite3_errmsg(db));
  }
  sqlite3_bind_int64(stmt, 1, id);
  if (key) sqlite3_bind_text(stmt, 2, key->data(), static_cast<int>(key->size()), SQLITE_STATIC);
  int rc;
  while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) row(stmt);
  Status status = rc == SQLITE_DONE ? Status::Ok() : Status::Internal("labels", sqlite3_errmsg(db));
  sqlite3_finalize(stmt);
  return status;
}

std::string ColumnText(sqlite3_stmt* stmt, int column) {
  return std::string(reinterpret_cast<const char*>(sqlite3_column_text(stmt, column)),
                     static_cast<size_t>(sqlite3_column_bytes(stmt, column)));
}

// label(id, key)
void LabelFunction(sqlite3_context* ctx, int, sqlite3_value** argv) {
  Result<int64_t> id = internal::IntegerArg(argv[0], "label", 0, "a motion id");
  if (!id.ok()) return Fail(ctx, id.status());
  Result<std::string> key = internal::TextArg(argv[1], "label", 1, "a label key");
  if (!key.ok()) return Fail(ctx, key.status());
  std::optional<std::string> value;
  Status s = QueryLabels(sqlite3_context_db_handle(ctx),
                         "SELECT value FROM main.labels WHERE motion_id = ?1 AND key = ?2", *id,
                         &*key, [&](sqlite3_stmt* stmt) { value = ColumnText(stmt, 0); });
  if (!s.ok()) return Fail(ctx, s);
  if (!value) return sqlite3_result_null(ctx);
  sqlite3_result_text(ctx, value->data(), static_cast<int>(value->size()), SQLITE_TRANSIENT);
}

// labels(id)
void LabelsFunction(sqlite3_context* ctx, int, sqlite3_value** argv) {
  Result<int64_t> id = internal::IntegerArg(argv[0], "labels", 0, "a motion id");
  if (!id.ok()) return Fail(ctx, id.status());
  bool exists = false;
  Status s = QueryLabels(sqlite3_context_db_handle(ctx), "SELECT 1 FROM main.motions WHERE id = ?1",
                         *id, nullptr, [&](sqlite3_stmt*) { exists = true; });
  if (!s.ok()) return Fail(ctx, s);
  if (!exists) return sqlite3_result_null(ctx);
  nlohmann::json labels = nlohmann::json::object();
  s = QueryLabels(sqlite3_context_db_handle(ctx),
                  "SELECT key, value FROM main.labels WHERE motion_id = ?1 ORDER BY key", *id,
                  nullptr,
                  [&](sqlite3_stmt* stmt) { labels[ColumnText(stmt, 0)] = ColumnText(stmt, 1); });
  if (!s.ok()) return Fail(ctx, s);
  // replace, not throw: an exception must not unwind through SQLite's frames.
  const std::string text = labels.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  sqlite3_result_text(ctx, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT);
}

}  // namespace

Status RegisterSqlFunctions(sqlite3* db) {
  auto context = std::make_unique<FunctionContext>(db);
  FunctionContext* raw = context.get();
  // The module owns the context from here on (freed by SQLite when the connection closes, also
  // when the registration fails).
  if (internal::RegisterSimilarTable(db, context.release()) != SQLITE_OK) {
    return Status::Internal("similar", sqlite3_errmsg(db));
  }
  // label() and labels() read the calling connection, which may change in a statement: they
  // are not deterministic. similarity() reads the archive's last commit: neither.
  const int flags = SQLITE_UTF8;
  for (int argc = 2; argc <= 5; ++argc) {
    if (sqlite3_create_function_v2(db, "similarity", argc, flags, raw, SimilarityFunction, nullptr,
                                   nullptr, nullptr) != SQLITE_OK) {
      return Status::Internal("similarity", sqlite3_errmsg(db));
    }
  }
  if (sqlite3_create_function_v2(db, "label", 2, flags, nullptr, LabelFunction, nullptr, nullptr,
                                 nullptr) != SQLITE_OK ||
      sqlite3_create_function_v2(db, "labels", 1, flags, nullptr, LabelsFunction, nullptr, nullptr,
                                 nullptr) != SQLITE_OK) {
    return Status::Internal("label", sqlite3_errmsg(db));
  }
  return Status::Ok();
}

}  // namespace mocapdb::sql
